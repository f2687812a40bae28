"""Load a pythonfmu FMU with fmpy, run one step, free it and exit (for test_pythonfmu_exit).

usage: python pythonfmu_exit_probe.py FMU guarded|unguarded|report
"guarded" installs orchestrator.core.pythonfmu_exit first; "unguarded" is fmpy alone, as any
Python host that loads the FMU would be; "report" releases the libraries before exit and prints
which.
"""
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

if sys.argv[2] == "guarded":
    from orchestrator.core import pythonfmu_exit
    pythonfmu_exit.install()

description = read_model_description(sys.argv[1])
slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(sys.argv[1]),
                  modelIdentifier=description.coSimulation.modelIdentifier, instanceName="probe")
slave.instantiate()
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
slave.doStep(0.0, 0.01)
slave.terminate()
slave.freeInstance()
slave.freeLibrary()
print("freed")
if sys.argv[2] == "report":
    from orchestrator.core import pythonfmu_exit
    print(pythonfmu_exit.release_pythonfmu_libraries())
