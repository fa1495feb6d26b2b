# One executable per header of include/quadctl/control (and trajectory/flat_reference.hpp, which
# the controller owns).
quadctl_add_test(control_types_test SOURCES types_test.cpp LABELS control)
quadctl_add_test(control_baseline_controller_test SOURCES baseline_controller_test.cpp LABELS control)
quadctl_add_test(control_projection_test SOURCES projection_test.cpp LABELS control)
quadctl_add_test(control_command_filter_test SOURCES command_filter_test.cpp LABELS control)
quadctl_add_test(control_flat_reference_test SOURCES flat_reference_test.cpp LABELS control)
quadctl_add_test(control_lyapunov_test SOURCES lyapunov_test.cpp LABELS control)
quadctl_add_test(control_adaptive_backstepping_test SOURCES adaptive_backstepping_test.cpp LABELS control)
