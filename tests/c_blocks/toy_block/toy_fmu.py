"""Not used: its presence makes the toy folder a block folder whose table the C block uses."""
