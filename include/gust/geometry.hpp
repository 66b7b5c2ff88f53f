// All of gust/geometry: SO(3) basics, ZYX Euler angles, MRP chart (boxplus/boxminus), frames.
#pragma once

#include "gust/geometry/euler.hpp"
#include "gust/geometry/frames.hpp"
#include "gust/geometry/mrp.hpp"
#include "gust/geometry/so3.hpp"
