"""Plants of other simulators on the other side of an nncontrol loop.

* `nncontrol_plant.wire`: the wire contract (docs/reference/wire-contract.md) in Python with
  iceoryx2's own bindings: the messages as ctypes structures, the services, the waits.
* `nncontrol_plant.mujoco`: a MuJoCo model as the plant process
  (`python -m nncontrol_plant.mujoco MODEL.xml --scenario FILE --run-id ID`).
"""
