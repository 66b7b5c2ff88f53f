// A flight-stack translation unit with the path-following guidance and the PID position
// controller with disturbance feed-forward (float, as on a microcontroller).
#include <gust/control/guidance.hpp>
#include <gust/control/pid.hpp>
#include <cstdio>
int main() {
  gust::PathGuidance<float> guidance;
  guidance.set_path({gust::Vec3<float>(0, 0, 1), gust::Vec3<float>(2, 0, 1)});
  gust::PidPositionController<float> pid;
  gust::ControllerInput<float> in;
  in.reference = &guidance;
  in.dt = 0.01f;
  in.disturbance.force_W = gust::Vec3<float>(0.3f, 0, 0);
  in.disturbance.valid = true;
  gust::AttitudeThrustSetpoint<float> sp;
  for (int k = 0; k < 100; ++k) {
    in.t = 0.01f * k;
    guidance.update(in.state.p_W);
    pid.compute(in, &sp);
  }
  std::printf("%g\n", static_cast<double>(sp.thrust));
}
