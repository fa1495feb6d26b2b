// Umbrella header for the header-only part of quadctl.
#pragma once

#include "quadctl/control.hpp"
#include "quadctl/core/error.hpp"
#include "quadctl/core/status.hpp"
#include "quadctl/core/types.hpp"
#include "quadctl/estimation.hpp"
#include "quadctl/model.hpp"
#include "quadctl/trajectory.hpp"
#include "quadctl/trajectory/flat_reference.hpp"
