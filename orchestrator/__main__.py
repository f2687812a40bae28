from . import launch

launch.command()   # a supervised run's child starts before the command's imports
