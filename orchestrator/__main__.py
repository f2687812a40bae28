from . import launch

code = launch.main()   # first: a supervised run's child starts before the command's imports
from .cli import exit_after  # noqa: E402 - after the child's start, on purpose

exit_after(code)
