// All of gust/control: the controller interface, path-following guidance, acceleration → thrust
// + attitude, and the PID position controller (paper §IV-A–C).
#pragma once

#include "gust/control/acceleration_to_attitude.hpp"
#include "gust/control/controller.hpp"
#include "gust/control/guidance.hpp"
#include "gust/control/pid.hpp"
