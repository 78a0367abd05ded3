"""Drives a Co-Simulation FMU through FMPy's low-level API, for tests/fmu_export.rs:
tunable parameters set between steps.

    python fmu_tune.py JOB.json REPORT.json

JOB.json: {"fmu", "step_size", "inputs" ({name: number}, set before initialisation
ends), "record" (names read after every action), "instances" (a list of action lists)}.
An action is {"step": n} (n doStep calls of step_size) or {"set": name, "value": x}
(fmi2SetReal / fmi3SetFloat64 of one variable). Each list runs on a fresh instance:
instantiate, enter initialisation at t = 0, set the inputs, exit, then the actions in
order, even after one fails. The report gives fmpy.validation's problems and, per
action, its status ("ok" or the exception FMPy raised), the FMU's log lines during it,
and the recorded values afterwards as the bits of the doubles (exact through JSON).
The script checks nothing itself: the test reads the report. Exit code 0 once written.
"""

import json
import struct
import sys
from ctypes import byref

import fmpy
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu


def bits(x):
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def text(b):
    return b.decode("utf-8", "replace") if isinstance(b, bytes) else str(b)


class Driver:
    """One instance of the FMU, its log collected."""

    def __init__(self, md, unzipdir, name):
        self.log = []
        self.version = md.fmiVersion
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        common = dict(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        if self.version == "2.0":
            def logger(environment, instance, status, category, message):
                self.log.append(f"[{status}] {text(category)}: {text(message)}")

            # As fmpy.simulation does it: the proxy formats the varargs message.
            self.callbacks = fmi2CallbackFunctions()
            self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
            self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            addLoggerProxy(byref(self.callbacks))
            self.fmu = FMU2Slave(**common)
            self.fmu.instantiate(callbacks=self.callbacks)
        else:
            def logger(environment, status, category, message):
                self.log.append(f"[{status}] {text(category)}: {text(message)}")

            self.fmu = FMU3Slave(**common)
            self.fmu.instantiate(logMessage=logger)
        self.time = 0.0

    def set(self, name, x):
        vr = [self.vr[name]]
        if self.version == "2.0":
            self.fmu.setReal(vr, [x])
        else:
            self.fmu.setFloat64(vr, [x])

    def get(self, name):
        vr = [self.vr[name]]
        if self.version == "2.0":
            return self.fmu.getReal(vr)[0]
        return self.fmu.getFloat64(vr)[0]

    def initialise(self, inputs):
        if self.version == "2.0":
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        for name, x in inputs.items():
            self.set(name, x)
        self.fmu.exitInitializationMode()

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h


def run_instance(md, unzipdir, job, actions, index):
    driver = Driver(md, unzipdir, f"tune{index}")
    driver.initialise(job["inputs"])
    records = []
    for action in actions:
        driver.log.clear()
        try:
            if "step" in action:
                for _ in range(action["step"]):
                    driver.step(job["step_size"])
            else:
                driver.set(action["set"], action["value"])
            status = "ok"
        except Exception as e:  # the FMU refused: the report says how
            status = f"{type(e).__name__}: {e}"
        values = {name: bits(driver.get(name)) for name in job["record"]}
        records.append(
            {"action": action, "status": status, "log": list(driver.log), "values": values}
        )
    driver.fmu.freeInstance()
    return records


def main():
    job_path, report_path = sys.argv[1], sys.argv[2]
    with open(job_path) as f:
        job = json.load(f)
    problems = validate_fmu(job["fmu"])
    md = read_model_description(job["fmu"])
    unzipdir = extract(job["fmu"])
    instances = [
        run_instance(md, unzipdir, job, actions, i)
        for i, actions in enumerate(job["instances"])
    ]
    with open(report_path, "w") as f:
        json.dump(
            {"fmpy": fmpy.__version__, "problems": problems, "instances": instances},
            f,
            indent=1,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
