// Umbrella for the trajectory layer: piecewise polynomials, minimum-derivative (minimum-snap)
// trajectories, position + yaw flat trajectories and closed-form references.
#pragma once

#include "quadctl/trajectory/analytic.hpp"
#include "quadctl/trajectory/flat_output.hpp"
#include "quadctl/trajectory/flat_trajectory.hpp"
#include "quadctl/trajectory/min_snap.hpp"
#include "quadctl/trajectory/polynomial.hpp"
