// Shared fixtures of the MPC tests: a straight-line reference source and seeded random OCP
// instances (initial state, path, disturbance), some chosen to saturate the inputs and some to
// activate the soft cross-track constraint.
#pragma once

#include <cmath>

#include "gust/control/controller.hpp"
#include "gust/mpc/config.hpp"
#include "gust/mpc/ocp.hpp"
#include "helpers/random.hpp"

namespace gust_test {

/// p_ref(τ) = p0 + v τ (+ ½ a τ²), tangent along the velocity (or `tangent` when v = 0).
template <typename Scalar = double>
class LineReference final : public gust::ReferenceSource<Scalar> {
 public:
  gust::Vec3<Scalar> p0 = gust::Vec3<Scalar>::Zero();
  gust::Vec3<Scalar> v = gust::Vec3<Scalar>::Zero();
  gust::Vec3<Scalar> a = gust::Vec3<Scalar>::Zero();
  gust::Vec3<Scalar> tangent = gust::Vec3<Scalar>::UnitZ();
  Scalar yaw = Scalar(0);
  Scalar t0 = Scalar(0);  ///< time offset (advanced by the closed-loop tests)

  gust::PositionReference<Scalar> reference_at(Scalar tau) const noexcept override {
    const Scalar t = t0 + tau;
    gust::PositionReference<Scalar> r;
    r.p_W = p0 + v * t + Scalar(0.5) * a * t * t;
    r.v_W = v + a * t;
    r.a_W = a;
    r.tangent_W = r.v_W.norm() > Scalar(1e-6) ? gust::Vec3<Scalar>(r.v_W.normalized()) : tangent;
    r.yaw = yaw;
    return r;
  }
};

struct Instance {
  gust::Vec<double, 9> x0;
  LineReference<double> ref;
  Eigen::Vector3d a_ext;
  const char* kind = "";
};

/// Instance i of a seeded family: kinds cycle through nominal, saturating (large velocity
/// errors, scaled by `speed`) and cross-track (lateral offset from a vertical or horizontal path, with a gust).
inline Instance random_instance(Rng& rng, int i, double speed = 1.0) {
  Instance in;
  in.x0.setZero();
  in.x0.segment<3>(0) = rng.vec<3>(-1, 1);
  in.x0.segment<3>(3) = rng.vec<3>(-1, 1);
  in.x0(6) = rng.uniform(-0.2, 0.2);
  in.x0(7) = rng.uniform(-0.2, 0.2);
  in.x0(8) = rng.uniform(-3, 3);
  in.a_ext = rng.vec<3>(-2, 2);
  in.ref.yaw = in.x0(8);
  switch (i % 4) {
    case 0:  // hold a point near the vehicle
      in.ref.p0 = in.x0.segment<3>(0) + rng.vec<3>(-0.4, 0.4);
      in.kind = "nominal";
      break;
    case 1:  // fast, close to the path: attitude (and often thrust) bounds are active
      in.ref.p0 = in.x0.segment<3>(0) + Eigen::Vector3d(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 0);
      in.x0.segment<3>(3) = speed * Eigen::Vector3d(rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5), rng.uniform(-2, 2));
      in.kind = "saturating";
      break;
    case 2:  // vertical landing path, vehicle offset sideways, gust along x
      in.ref.p0 = in.x0.segment<3>(0) + Eigen::Vector3d(rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), 0.5);
      in.ref.v = Eigen::Vector3d(0, 0, -rng.uniform(0.2, 0.8));
      in.a_ext.x() = rng.uniform(-4, 4);
      in.kind = "cross-track (vertical)";
      break;
    default:  // horizontal path with a gust pushing across it
      in.ref.p0 = in.x0.segment<3>(0) + Eigen::Vector3d(0, rng.uniform(-0.4, 0.4), 0);
      in.ref.v = Eigen::Vector3d(rng.uniform(0.5, 1.5), 0, 0);
      in.a_ext.y() = rng.uniform(-4, 4);
      in.kind = "cross-track (horizontal)";
      break;
  }
  return in;
}

/// Fills the NLP data of an instance (references sampled at τ = k Ts).
template <int NG>
void fill_data(const Instance& in, const gust::mpc::MpcConfig<double>& cfg,
               gust::mpc::OcpData<double, NG>& data) {
  data.a_ext = in.a_ext;
  for (int k = 0; k <= cfg.N; ++k) data.set_stage(k, in.ref.reference_at(k * cfg.Ts), in.x0(8), cfg);
}

}  // namespace gust_test
