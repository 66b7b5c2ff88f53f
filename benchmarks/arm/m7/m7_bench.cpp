// Cortex-M7 benchmark (issue 13): gust with Scalar = float on a bare-metal Cortex-M7 (QEMU's
// mps2-an500, semihosting output), on the recorded weight drop embedded as float constants
// (m7_inputs.h, generated from benchmarks/data/weight_drop_mocap_inputs.csv by run_m7.sh).
// Components, each compiled in only when its macro is defined (run_m7.sh builds one image per
// component to get its flash and RAM, and one with all for the instruction counts):
//   GUST_M7_EKF  one predict + update of DisturbanceEkf<float> per step (id 1)
//   GUST_M7_UKF  the same for DisturbanceUkf<float> (id 2)
//   GUST_M7_PID  one PidPositionController<float>::compute per step, fed the EKF's force when
//                the EKF is compiled in (id 5)
// Every measured call sits between gust_bench_begin/end(id) for the QEMU plugin
// (benchmarks/qemu/insn_between_markers.c, system mode). The program prints, as
// "gust-m7 <key> <value>" lines: per-step outputs (force, torque, thrust every 100 steps and at
// the end) for the comparison with the host float build (-DGUST_M7_HOST, same source), the
// size of each component's object, and its worst stack (stack painting around its whole run).
// No heap: runtime.hpp's _sbrk traps.
#include "runtime.hpp"

#include "../../qemu/gust_bench_markers.hpp"
#include "m7_inputs.h"  // kGustInputs[kGustInputRows][17]: t, T, η(3), p(3), v(3), rpy(3), ω(3)

#if defined(GUST_M7_EKF) || defined(GUST_M7_UKF)
#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#endif
#if defined(GUST_M7_PID)
#include "gust/control/pid.hpp"
#endif
#include "gust/geometry/euler.hpp"

namespace {

using V3 = gust::Vec3<float>;
[[maybe_unused]] V3 row3(int k, int c) { return V3(kGustInputs[k][c], kGustInputs[k][c + 1], kGustInputs[k][c + 2]); }

[[maybe_unused]] void out(const char* key, int k, double v) {
  m7::write("gust-m7 ");
  m7::write(key);
  m7::write(" ");
  m7::write_uint(static_cast<unsigned long long>(k));
  m7::write(" ");
  m7::write_sci(v);
  m7::write("\n");
}
void out_size(const char* key, unsigned long long v) {
  m7::write("gust-m7 ");
  m7::write(key);
  m7::write(" ");
  m7::write_uint(v);
  m7::write("\n");
}
[[maybe_unused]] bool reported(int k) { return k % 100 == 0 || k == kGustInputRows - 1; }

#if defined(GUST_M7_EKF) || defined(GUST_M7_UKF)
gust::DisturbanceFilterConfig<float> filter_config() {
  gust::DisturbanceFilterConfig<float> cfg;  // gust_bench_estimation's vehicle (hummingbird_700g)
  cfg.body.mass = 0.7f;
  cfg.body.inertia = V3(0.007f, 0.007f, 0.012f).asDiagonal();
  return cfg;
}

template <typename Filter>
gust::VehicleMeasurement<float> measurement(int k) {
  if constexpr (Filter::kAttitudeForm == gust::AttitudeForm::kQuaternion)
    return gust::VehicleMeasurement<float>::from_quaternion(row3(k, 5), row3(k, 8), gust::quaternion_from_euler(row3(k, 11)),
                                                           row3(k, 14));
  else
    return gust::VehicleMeasurement<float>::from_euler(row3(k, 5), row3(k, 8), row3(k, 11), row3(k, 14));
}

// The filters live in static storage (their RAM is .bss, as on a flight controller).
template <typename Filter>
bool run_filter(Filter& f, const char* name, unsigned id, V3* force_out) {
  m7::paint_stack();
  if (f.initialize(measurement<Filter>(0)) != gust::Status::kOk) return false;
  const std::size_t stack_init = m7::stack_used();  // initialize() alone
  int bad = 0;
  m7::paint_stack();  // then the steps (predict + update)
  for (int k = 1; k < kGustInputRows; ++k) {
    const gust::DisturbanceInput<float> u = gust::make_disturbance_input(kGustInputs[k - 1][1], row3(k - 1, 2));
    const gust::VehicleMeasurement<float> z = measurement<Filter>(k);
    const float dt = kGustInputs[k][0] - kGustInputs[k - 1][0];
    gust_bench_begin(id);
    const gust::Status s1 = f.predict(u, dt);
    const gust::Status s2 = f.update(z);
    gust_bench_end(id);
    bad += (s1 != gust::Status::kOk) + (s2 != gust::Status::kOk);
    if (force_out != nullptr) force_out[k] = f.force();
    if (reported(k)) {
      char key[32];
      int n = 0;
      for (const char* c = name; *c; ++c) key[n++] = *c;
      key[n++] = '_';
      for (int i = 0; i < 6; ++i) {
        key[n] = i < 3 ? 'f' : 't';
        key[n + 1] = static_cast<char>('x' + i % 3);
        key[n + 2] = 0;
        out(key, k, i < 3 ? double(f.force()(i)) : double(f.torque()(i - 3)));
      }
    }
  }
  const std::size_t stack_step = m7::stack_used();
  char key[32];
  int n = 0;
  for (const char* c = "stack_"; *c; ++c) key[n++] = *c;
  for (const char* c = name; *c; ++c) key[n++] = *c;
  key[n] = 0;
  out_size(key, stack_step > stack_init ? stack_step : stack_init);
  key[n] = '_';
  key[n + 1] = 's';
  key[n + 2] = 0;
  out_size(key, stack_step);
  key[n + 1] = 'i';
  out_size(key, stack_init);
  n = 0;
  for (const char* c = "bad_"; *c; ++c) key[n++] = *c;
  for (const char* c = name; *c; ++c) key[n++] = *c;
  key[n] = 0;
  out_size(key, static_cast<unsigned long long>(bad));
  return true;
}
#endif

#if defined(GUST_M7_EKF)
gust::DisturbanceEkf<float> g_ekf(filter_config());
#if defined(GUST_M7_PID)
V3 g_force[kGustInputRows];  // the EKF's estimate per step, the PID's feed-forward (benchmark data)
#else
V3* const g_force = nullptr;
#endif
#endif
#if defined(GUST_M7_UKF)
gust::DisturbanceUkf<float> g_ukf(filter_config());
#endif

#if defined(GUST_M7_PID)
class HoverReference final : public gust::ReferenceSource<float> {
 public:
  gust::PositionReference<float> reference_at(float) const noexcept override {
    gust::PositionReference<float> r;
    r.p_W = V3(0.0f, 0.0f, 1.5f);
    return r;
  }
};
gust::PidPositionController<float> g_pid;
HoverReference g_ref;

void run_pid(const V3* force) {
  gust::AttitudeThrustSetpoint<float> sp;
  int bad = 0;
  m7::paint_stack();
  for (int k = 0; k < kGustInputRows; ++k) {
    gust::ControllerInput<float> in;
    in.t = kGustInputs[k][0];
    in.dt = 0.01f;
    in.reference = &g_ref;
    in.state.p_W = row3(k, 5);
    in.state.v_W = row3(k, 8);
    in.state.q_W_B = gust::quaternion_from_euler(row3(k, 11));
    in.state.omega_B = row3(k, 14);
    in.disturbance.force_W = force != nullptr ? force[k] : V3::Zero();
    in.disturbance.valid = true;
    gust_bench_begin(5);
    const gust::Status st = g_pid.compute(in, &sp);
    gust_bench_end(5);
    bad += !gust::is_ok(st);
    if (reported(k)) {
      out("pid_thrust", k, double(sp.thrust));
      out("pid_qx", k, double(sp.q_W_B.x()));
      out("pid_qy", k, double(sp.q_W_B.y()));
    }
  }
  out_size("stack_pid", m7::stack_used());
  out_size("bad_pid", static_cast<unsigned long long>(bad));
}
#endif

}  // namespace

int main() {
  m7::write("gust-m7 start\n");
  gust_bench::measure_marker_overhead();
  out_size("rows", kGustInputRows);
  const V3* force = nullptr;
#if defined(GUST_M7_EKF)
  out_size("sizeof_ekf", sizeof(g_ekf));
  if (!run_filter(g_ekf, "ekf", 1, g_force)) m7::write("gust-m7 ekf initialisation failed\n");
  force = g_force;
#endif
#if defined(GUST_M7_UKF)
  out_size("sizeof_ukf", sizeof(g_ukf));
  if (!run_filter(g_ukf, "ukf", 2, nullptr)) m7::write("gust-m7 ukf initialisation failed\n");
#endif
#if defined(GUST_M7_PID)
  out_size("sizeof_pid", sizeof(g_pid));
  run_pid(force);
#endif
  (void)force;
  m7::write("gust-m7 done\n");
  return 0;
}
