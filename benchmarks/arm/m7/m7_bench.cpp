// Cortex-M7 benchmark (issue 13): gust with Scalar = float on a bare-metal Cortex-M7 (QEMU's
// mps2-an500, semihosting output), on the recorded weight drop embedded as float constants
// (m7_inputs.h, generated from benchmarks/data/weight_drop_mocap_inputs.csv by run_m7.sh).
// Components, each compiled in only when its macro is defined (run_m7.sh builds one image per
// component to get its flash and RAM, and one with all for the instruction counts):
//   GUST_M7_EKF  one predict + update of DisturbanceEkf<float> per step (id 1)
//   GUST_M7_UKF  the same for DisturbanceUkf<float> (id 2)
//   GUST_M7_PID  one PidPositionController<float>::compute per step, fed the EKF's force when
//                the EKF is compiled in (id 5)
//   GUST_M7_MPC  the MPC (float, N = 20): MpcController<float>::compute in closed loop on
//                gust_bench_mpc's synthetic landing through a gust (id 30, 400 calls), then the
//                RTI call of SqpSolver<float, 0> and <float, 2> on the recorded closed loop,
//                split into setup / preparation / feedback (ids 11-13, 21-23) and whole (10, 20).
//                The MPC sizes its std::vectors at construction: this image (only) gets a
//                start-up arena (operator new bumps through a static buffer; delete traps) and
//                prints how much of it each construction took and that the runs took none.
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
#if defined(GUST_M7_MPC)
#include <new>

#include "../../common/synthetic_landing.hpp"
#include "gust/mpc/mpc.hpp"
#endif
#include "gust/geometry/euler.hpp"

#if defined(GUST_M7_MPC) && !defined(GUST_M7_HOST)
// The start-up arena of the MPC image: allocations only ever grow it (nothing is freed), and it
// is reported before and after the measured runs.
namespace m7 {
constexpr std::size_t kArenaBytes = 512 * 1024;
alignas(8) unsigned char g_arena[kArenaBytes];
std::size_t g_arena_used = 0;
std::size_t arena_used() { return g_arena_used; }
}  // namespace m7
void* operator new(std::size_t n) {
  const std::size_t start = (m7::g_arena_used + 7u) & ~std::size_t(7);
  if (start + n > m7::kArenaBytes) {
    m7::write("gust-m7: start-up arena exhausted\n");
    m7::exit_program(false);
  }
  m7::g_arena_used = start + n;
  return m7::g_arena + start;
}
void* operator new[](std::size_t n) { return operator new(n); }
// Over-aligned types (Eigen's fixed-size vectors ask for 16 bytes) come through these.
void* operator new(std::size_t n, std::align_val_t a) {
  const std::size_t al = static_cast<std::size_t>(a);
  m7::g_arena_used = (m7::g_arena_used + al - 1) & ~(al - 1);
  return operator new(n);
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete[](void*) noexcept { gust_m7_fault(); }
void operator delete[](void*, std::size_t) noexcept { gust_m7_fault(); }
void operator delete(void*, std::align_val_t) noexcept { gust_m7_fault(); }
void operator delete(void*, std::size_t, std::align_val_t) noexcept { gust_m7_fault(); }
void operator delete[](void*, std::align_val_t) noexcept { gust_m7_fault(); }
void operator delete[](void*, std::size_t, std::align_val_t) noexcept { gust_m7_fault(); }
// libstdc++'s containers report impossible sizes through these; the library's are built with
// exceptions (they would pull in the unwinder and malloc), so they trap here instead.
namespace std {
void __throw_length_error(const char*) { gust_m7_fault(); }
void __throw_bad_alloc() { gust_m7_fault(); }
void __throw_bad_array_new_length() { gust_m7_fault(); }
}  // namespace std
#elif defined(GUST_M7_MPC)
namespace m7 {
inline std::size_t arena_used() { return 0; }
}  // namespace m7
#endif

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

#if defined(GUST_M7_MPC)
using MpcVecX = gust::Vec<float, 9>;
using gust::mpc::MpcConfig;

using LandingReference = gust_bench::LandingReference<float>;

constexpr int kMpcCalls = 400;
struct MpcSample {
  float t;
  MpcVecX x;
  V3 f;
};
MpcSample g_landing[kMpcCalls];  // benchmark data: the closed loop's states and force estimates

// Static storage constructed in main (placement new), so that each construction's arena use
// can be measured.
alignas(gust::mpc::MpcController<float>) unsigned char g_ctrl_buf[sizeof(gust::mpc::MpcController<float>)];
alignas(gust::mpc::SqpSolver<float, 0>) unsigned char g_sqp0_buf[sizeof(gust::mpc::SqpSolver<float, 0>)];
alignas(gust::mpc::SqpSolver<float, 2>) unsigned char g_sqp2_buf[sizeof(gust::mpc::SqpSolver<float, 2>)];
alignas(gust::mpc::OcpData<float, 0>) unsigned char g_data0_buf[sizeof(gust::mpc::OcpData<float, 0>)];
alignas(gust::mpc::OcpData<float, 2>) unsigned char g_data2_buf[sizeof(gust::mpc::OcpData<float, 2>)];

// The microcontroller configuration: the SQP's defaults without the QP's interior point
// fallback, so that the solver does not allocate the interior point's workspace (about half
// its memory). The SQP's own fallbacks (the shifted plan, then hover) still cover a failed QP.
gust::mpc::SqpOptions<float> m7_sqp_options() {
  gust::mpc::SqpOptions<float> o;
  o.qp.fallback_to_ipm = false;
  return o;
}

// gust_bench_mpc's synthetic_landing, in float: the RTI controller in closed loop on its model.
void run_mpc_controller() {
  const std::size_t a0 = m7::arena_used();
  gust::mpc::MpcControllerConfig<float> cfg;
  cfg.sqp = m7_sqp_options();
  auto* mpc = new (g_ctrl_buf) gust::mpc::MpcController<float>(cfg);
  out_size("sizeof_mpc_controller", sizeof(gust::mpc::MpcController<float>));
  out_size("arena_mpc_controller", m7::arena_used() - a0);
  gust_bench::SyntheticLanding<float> loop(cfg);
  int bad = 0;
  gust::Status worst = gust::Status::kOk;
  const std::size_t a1 = m7::arena_used();
  m7::paint_stack();
  for (int i = 0; i < kMpcCalls; ++i) {
    const gust::Status st = loop.step(
        *mpc, i, [&](float t, const MpcVecX& x, const V3& f_est) { g_landing[i] = {t, x, f_est}; },
        [](auto&& call) {
          gust_bench_begin(30);
          const gust::Status s = call();
          gust_bench_end(30);
          return s;
        });
    bad += !gust::is_ok(st);
    worst = gust::worst(worst, st);
    if (i % 50 == 0 || i == kMpcCalls - 1) {
      out("mpc_thrust", i, double(loop.setpoint().thrust));
      out("mpc_px", i, double(loop.state()(0)));
      out("mpc_pz", i, double(loop.state()(2)));
    }
  }
  out_size("stack_mpc_controller", m7::stack_used());
  out_size("arena_mpc_controller_runs", m7::arena_used() - a1);
  out_size("bad_mpc_controller", static_cast<unsigned long long>(bad));
  m7::write("gust-m7 worst_status_mpc_controller ");
  m7::write(gust::to_string(worst));
  m7::write("\n");
}

// One pass of RTI calls of SqpSolver<float, NG> over the recorded landing: each phase in its own
// id (split) or the whole call.
template <int NG>
void rti_pass(gust::mpc::SqpSolver<float, NG>& sqp, gust::mpc::OcpData<float, NG>& data, const MpcConfig<float>& cfg,
              bool split, unsigned id_total, const char* name) {
  LandingReference ref;
  int bad = 0, active = 0;
  gust::Status worst = gust::Status::kOk;
  double sink = 0;
  const unsigned id_setup = id_total + 1, id_prep = id_total + 2, id_fb = id_total + 3;
  m7::paint_stack();
  for (int i = 0; i < kMpcCalls; ++i) {
    const MpcSample& s = g_landing[i];
    gust_bench_begin(split ? id_setup : id_total);
    if (sqp.initialized()) sqp.shift(0.01f / cfg.Ts, data.a_ext);
    ref.t0 = s.t;
    data.a_ext = s.f / cfg.mass;
    for (int k = 0; k <= cfg.N; ++k) data.set_stage(k, ref.reference_at(static_cast<float>(k) * cfg.Ts), s.x(8), cfg);
    if (!sqp.initialized()) sqp.initialize(data, s.x);
    if (split) {
      gust_bench_end(id_setup);
      gust_bench_begin(id_prep);
    }
    const gust::Status sp = sqp.prepare(data);
    if (split) {
      gust_bench_end(id_prep);
      gust_bench_begin(id_fb);
    }
    const gust::Status sf = sqp.feedback(s.x);
    gust_bench_end(split ? id_fb : id_total);
    bad += (sp != gust::Status::kOk) + (sf != gust::Status::kOk);
    worst = gust::worst(worst, gust::worst(sp, sf));
    if constexpr (NG > 0) {
      const auto& sol = sqp.solution();
      bool act = false;
      for (std::size_t k = 1; k < sol.s_lb.size(); ++k) act = act || sol.s_lb[k].maxCoeff() > 0 || sol.s_ub[k].maxCoeff() > 0;
      active += act;
    }
    sink += double(sqp.first_input().sum());
    if (!split && (i % 50 == 0 || i == kMpcCalls - 1)) {
      char key[32];
      int n = 0;
      for (const char* c = name; *c; ++c) key[n++] = *c;
      for (const char* c = "_u0"; *c; ++c) key[n++] = *c;
      key[n] = 0;
      out(key, i, double(sqp.first_input()(0)));
    }
  }
  char key[40];
  int n = 0;
  for (const char* c = "stack_"; *c; ++c) key[n++] = *c;
  for (const char* c = name; *c; ++c) key[n++] = *c;
  key[n] = 0;
  out_size(key, m7::stack_used());
  n = 0;
  for (const char* c = "soft_active_"; *c; ++c) key[n++] = *c;
  for (const char* c = name; *c; ++c) key[n++] = *c;
  key[n] = 0;
  out_size(key, static_cast<unsigned long long>(active));
  n = 0;
  for (const char* c = "bad_"; *c; ++c) key[n++] = *c;
  for (const char* c = name; *c; ++c) key[n++] = *c;
  key[n] = 0;
  out_size(key, static_cast<unsigned long long>(bad));
  m7::write("gust-m7 worst_status_");
  m7::write(name);
  m7::write(" ");
  m7::write(gust::to_string(worst));
  m7::write("\n");
  (void)sink;
}

template <int NG>
void run_rti(unsigned char* sqp_buf, unsigned char* data_buf, unsigned id_total, const char* name) {
  MpcConfig<float> cfg = MpcConfig<float>::hummingbird();
  cfg.soft.enabled = NG > 0;
  const std::size_t a0 = m7::arena_used();
  auto* sqp = new (sqp_buf) gust::mpc::SqpSolver<float, NG>(cfg, m7_sqp_options());
  auto* data = new (data_buf) gust::mpc::OcpData<float, NG>(cfg.N);
  char key[40];
  int n = 0;
  for (const char* c = "arena_"; *c; ++c) key[n++] = *c;
  for (const char* c = name; *c; ++c) key[n++] = *c;
  key[n] = 0;
  out_size(key, m7::arena_used() - a0);
  const std::size_t a1 = m7::arena_used();
  for (int pass = 0; pass < 2; ++pass) {  // phases, then whole calls, each from a reset solver
    sqp->reset();
    rti_pass<NG>(*sqp, *data, cfg, pass == 0, id_total, name);
  }
  if (m7::arena_used() != a1) m7::write("gust-m7 the RTI calls allocated\n");
  // The objects are never destroyed (static storage; their destructors would free).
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
#if defined(GUST_M7_MPC)
  run_mpc_controller();
  out_size("sizeof_sqp_plain", sizeof(gust::mpc::SqpSolver<float, 0>) + sizeof(gust::mpc::OcpData<float, 0>));
  out_size("sizeof_sqp_soft", sizeof(gust::mpc::SqpSolver<float, 2>) + sizeof(gust::mpc::OcpData<float, 2>));
  run_rti<0>(g_sqp0_buf, g_data0_buf, 10, "rti_plain");
  run_rti<2>(g_sqp2_buf, g_data2_buf, 20, "rti_soft");
  out_size("arena_total", m7::arena_used());
#endif
  (void)force;
  m7::write("gust-m7 done\n");
  return 0;
}
