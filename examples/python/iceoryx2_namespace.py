"""The iceoryx2 configuration a peer in another language sets to meet our processes (the
snippet of docs/reference/wire-contract.md, which tests/fmu/test_examples.py checks is this
file's marked region): prints the node's root path and prefix, which
tests/python/test_package_examples.py compares with `plant-service contract`."""

# [readme: iceoryx2-namespace]
import os
import iceoryx2 as iox2

uid = os.geteuid()
private = f"/tmp/nncontrol-{uid}"
os.makedirs(private, mode=0o700, exist_ok=True)
st = os.lstat(private)
assert st.st_uid == uid and (st.st_mode & 0o077) == 0, f"{private} is not yours alone"
config = iox2.config.default()
config.global_cfg.root_path = iox2.Path.new(f"{private}/iceoryx2/")
config.global_cfg.prefix = iox2.FileName.new(f"nnc{uid}_")
node = iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)
# [/readme: iceoryx2-namespace]

cfg = node.config.global_cfg
print(cfg.root_path.to_string(), cfg.prefix.to_string())
