// All of gust/numerics: integrators, numerical Jacobians, covariance health.
#pragma once

#include "gust/numerics/covariance.hpp"
#include "gust/numerics/small_linalg.hpp"
#include "gust/numerics/integrators.hpp"
#include "gust/numerics/numerical_jacobian.hpp"
