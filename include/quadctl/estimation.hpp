// Umbrella for the estimation layer.
#pragma once

#include "quadctl/estimation/mocap_estimator.hpp"
