// Umbrella header: includes the whole public API of gust (except the simulator, gust/sim/,
// and the optional Ipopt reference backend). Prefer the stage headers in larger projects.
#pragma once

#include "gust/core/assert.hpp"
#include "gust/core/index.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/geometry.hpp"
#include "gust/numerics.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/model/wrench_estimate.hpp"
#include "gust/control.hpp"
