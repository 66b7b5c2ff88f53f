// A user file that constructs and calls the soft-constrained MPC controller.
#include <gust/mpc/mpc.hpp>
#include <cstdio>
struct Hold final : gust::ReferenceSource<double> {
  gust::PositionReference<double> reference_at(double) const noexcept override {
    gust::PositionReference<double> r; r.p_W = gust::Vec3<double>(1, 0, 1); return r; }
};
int main() {
  gust::mpc::MpcControllerConfig<double> cfg;
  cfg.ocp.soft.enabled = true;
  gust::mpc::SoftMpcController<double> mpc(cfg);
  Hold ref;
  gust::ControllerInput<double> in;
  in.reference = &ref;
  gust::AttitudeThrustSetpoint<double> sp;
  for (int k = 0; k < 10; ++k) { in.t = 0.01 * k; in.dt = 0.01; mpc.compute(in, &sp); }
  std::printf("%g\n", sp.thrust);
}
