"""winch_controller: a reference constant-tension winch controller node (see winch_controller.node)."""
