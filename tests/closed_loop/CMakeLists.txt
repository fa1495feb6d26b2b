# Closed-loop regressions of the controllers (tests/support/closed_loop.hpp: RK4 plant).
quadctl_add_test(closed_loop_pickup_test SOURCES pickup_test.cpp LABELS closed_loop)
