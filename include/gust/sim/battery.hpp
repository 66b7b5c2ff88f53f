// Needs C++ exceptions (offline code: simulator); #errors without them.
// LiPo battery for the simulator: open-circuit voltage as a function of state of charge, an
// ohmic internal resistance and one RC polarisation branch (the Thevenin equivalent circuit of
// Chen & Rincón-Mora 2006, "Accurate electrical battery model capable of predicting runtime and
// I–V performance", IEEE Trans. Energy Conversion 21(2)), discharged by the electrical power the
// motors draw. The terminal voltage therefore sags under load and drops with discharge — which
// is why the paper's rotor maps depend on battery voltage (§II-B).
#pragma once

#include <array>
#include <cmath>

#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"

namespace gust::sim {

struct BatteryParams {
  int cells = 3;                    ///< cells in series (3S, as a Hummingbird flies)
  double capacity_Ah = 2.2;         ///< rated capacity [A h] (a 2200 mAh 3S pack)
  double r0_ohm = 0.045;            ///< ohmic resistance of pack + wiring [Ω] (≈ 12 mΩ/cell + leads)
  double r1_ohm = 0.015;            ///< polarisation resistance [Ω]
  double c1_farad = 2000.0;         ///< polarisation capacitance [F] (τ = R1 C1 = 30 s)
  double initial_soc = 0.9;         ///< state of charge at t = 0 (0…1)
  /// Per-cell open-circuit voltage at SoC = 0, 0.1, …, 1.0 — a typical LiPo curve (the shape of
  /// manufacturers' 0.1C discharge curves; 4.20 V full, ≈ 3.3 V empty).
  std::array<double, 11> ocv_per_cell = {3.30, 3.60, 3.69, 3.73, 3.77, 3.80,
                                          3.84, 3.88, 3.94, 4.04, 4.20};

  Validation validate() const {
    Validation v("battery");
    v.require(cells >= 1, "cells", "must be >= 1");
    v.positive("capacity_Ah", capacity_Ah).non_negative("r0_ohm", r0_ohm);
    v.non_negative("r1_ohm", r1_ohm).positive("c1_farad", c1_farad);
    v.in_range("initial_soc", initial_soc, 0.0, 1.0);
    for (std::size_t i = 0; i + 1 < ocv_per_cell.size(); ++i)
      v.require(ocv_per_cell[i] < ocv_per_cell[i + 1], "ocv_per_cell", "must be strictly increasing");
    return v;
  }
};

class Battery {
 public:
  explicit Battery(const BatteryParams& p = {}) : p_(validated(p)) { reset(); }

  void reset() {
    soc_ = p_.initial_soc;
    v_rc_ = 0.0;
    current_ = 0.0;
    voltage_ = open_circuit_voltage();
  }

  /// Pack open-circuit voltage at the present state of charge (linear interpolation).
  double open_circuit_voltage() const {
    const double s = soc_ < 0.0 ? 0.0 : (soc_ > 1.0 ? 1.0 : soc_);
    const double x = s * 10.0;
    const int i = x >= 10.0 ? 9 : static_cast<int>(x);
    const double f = x - i;
    return p_.cells * (p_.ocv_per_cell[i] * (1.0 - f) + p_.ocv_per_cell[i + 1] * f);
  }

  /// Advances by dt [s] while the load draws `power_W`. The load is a constant-power sink, so the
  /// terminal voltage solves V = E − (P/V) R0 with E = OCV − V_rc (the larger root; if the power
  /// exceeds what the pack can deliver, V = E/2, the maximum-power point).
  void step(double power_W, double dt) {
    const double e = open_circuit_voltage() - v_rc_;
    const double disc = e * e - 4.0 * power_W * p_.r0_ohm;
    voltage_ = disc > 0.0 ? 0.5 * (e + std::sqrt(disc)) : 0.5 * e;
    current_ = voltage_ > 0.0 ? power_W / voltage_ : 0.0;
    // Exact discretisation of the RC branch for constant current over dt.
    const double tau = p_.r1_ohm * p_.c1_farad;
    const double a = std::exp(-dt / tau);
    v_rc_ = a * v_rc_ + (1.0 - a) * current_ * p_.r1_ohm;
    soc_ -= current_ * dt / (3600.0 * p_.capacity_Ah);
    if (soc_ < 0.0) soc_ = 0.0;
  }

  double voltage() const noexcept { return voltage_; }  ///< terminal voltage [V]
  double current() const noexcept { return current_; }  ///< load current [A]
  double soc() const noexcept { return soc_; }
  const BatteryParams& params() const noexcept { return p_; }

 private:
  BatteryParams p_;
  double soc_ = 1.0, v_rc_ = 0.0, current_ = 0.0, voltage_ = 0.0;
};

}  // namespace gust::sim
