#!/usr/bin/env python3
"""The Python sliding-mode controller (examples/python/vsc_sliding_mode.py) that misbehaves
on purpose at step `at_step`, for tests/python_components.rs: the orchestrator must name it
within the timeout and keep every whole step in the log.

fault = "die"           exits with code 9 in the middle of the step
fault = "hang"          never answers the step (sleeps)
fault = "spin"          never answers the step (a busy loop)
fault = "bad_crc"       publishes the step with a CRC that does not match
fault = "wrong_length"  publishes one value fewer than it declares (with a right CRC)
fault = "error"         reports a failure of its own (status Failed, then a Failed sample)
fault = "end"           asks to end the simulation after the step (EndSimulation)
"""

import copy
import os
import struct
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "examples", "python"))

import simbench_component as sc  # noqa: E402
from vsc_sliding_mode import DESCRIPTION, SlidingModeYaw  # noqa: E402

FAULTS = ["none", "die", "hang", "spin", "bad_crc", "wrong_length", "error", "end"]

# Set when the next published sample is to be broken.
BREAK = {"how": None}
_publish = sc.Ports.publish


def _broken_publish(self, stage, instant, t, compute_ns, values):
    how, BREAK["how"] = BREAK["how"], None
    if how == "wrong_length":
        return _publish(self, stage, instant, t, compute_ns, values[:-1])
    if how != "bad_crc":
        return _publish(self, stage, instant, t, compute_ns, values)
    # As Ports.publish, with the CRC of other values.
    self.out_alive += 1
    payload = struct.pack(f"<{len(values)}d", *values)
    header = sc.OutputHeader(instant=instant, time=t, alive=self.out_alive,
                             compute_ns=compute_ns, stage=stage, count=len(values))
    header.crc = sc.output_crc(header, payload) ^ 0x1
    sample = self.out.loan_slice_uninit(len(values))
    sc.ctypes.memmove(sample.user_header_ptr, sc.ctypes.byref(header), sc.ctypes.sizeof(header))
    sc.ctypes.memmove(sample.payload_ptr, payload, len(payload))
    sample.assume_init().send()


sc.Ports.publish = _broken_publish


class Misbehaving(SlidingModeYaw):
    def describe(self):
        d = copy.deepcopy(DESCRIPTION)
        d["kind"] = "misbehaving_vsc"
        d["summary"] = "the Python sliding-mode controller, misbehaving on purpose at one step"
        d["variables"][0:0] = [
            {"name": "fault", "causality": "parameter", "type": "choice", "choices": FAULTS,
             "start": "none", "description": "what goes wrong at at_step"},
            {"name": "at_step", "causality": "parameter", "type": "integer", "start": 0,
             "description": "the step it goes wrong at"},
        ]
        return d

    def set_parameters(self, p):
        self.fault = p["fault"]
        self.at_step = int(p["at_step"])
        self.steps = 0
        super().set_parameters(p)

    def do_step(self, t, h, inputs):
        k = self.steps
        self.steps += 1
        if k == self.at_step:
            if self.fault == "die":
                print(f"misbehaving: dying on purpose at step {k}", file=sys.stderr, flush=True)
                os._exit(9)
            if self.fault == "hang":
                time.sleep(3600)
            if self.fault == "spin":
                while True:
                    pass
            if self.fault == "error":
                raise sc.ComponentError(f"failing on purpose at step {k}")
            if self.fault in ("bad_crc", "wrong_length"):
                BREAK["how"] = self.fault
            if self.fault == "end":
                outputs = super().do_step(t, h, inputs)
                return sc.EndSimulation(outputs, f"the test sequence is over at step {k}")
        return super().do_step(t, h, inputs)


if __name__ == "__main__":
    sys.exit(sc.main(Misbehaving()))
