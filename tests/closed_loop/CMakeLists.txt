# Closed-loop regressions of the controllers (tests/support/closed_loop.hpp: RK4 plant).
quadctl_add_test(closed_loop_pickup_test SOURCES pickup_test.cpp LABELS closed_loop)
quadctl_add_test(closed_loop_robustness_test SOURCES robustness_test.cpp LABELS closed_loop)
quadctl_add_test(closed_loop_delay_margin_test SOURCES delay_margin_test.cpp LABELS closed_loop)
quadctl_add_test(closed_loop_noise_drift_test SOURCES noise_drift_test.cpp LABELS closed_loop)
