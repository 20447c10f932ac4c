# The rig of the multi-host tests (deploy/netns-hosts.sh up 4): plant and sensor emulator on a
# "real-time simulator" (host 1), the mpc on the "target computer" (host 2), the actuator gateway
# beside the bus (host 3), the supervisor on host 4 (run it there: deploy/netns-hosts.sh exec 4
# build/bin/scvbench run SCENARIO --placement config/placement/netns-4.yaml). The bin_dir default
# is the supervisor's own: the namespaces share this machine's file system.
supervisor: ctl
ssh_options: [-F, /run/scvbench-netns/ssh_config]
hosts:
  sim: {address: 10.77.0.1, ssh: root@10.77.0.1}
  target: {address: 10.77.0.2, ssh: root@10.77.0.2}
  rig: {address: 10.77.0.3, ssh: root@10.77.0.3}
  ctl: {address: 10.77.0.4}
services:
  plant: sim
  sensor-emulator: sim
  mpc: target
  actuator-gateway: rig
