#!/bin/sh
# Guest side of the vm_socketcan test (inside tests/vm/vm-run.sh's VM, in /opt/lqdg, root,
# vcan0 up, can-utils on PATH): the SocketCAN driver's tests against the real kernel, with
# candump, cansend and cangen as its peers (tests/vm/test_socketcan_vm.cpp).
set -u
start=$(date +%s)
./test_socketcan_vm --gtest_color=no
status=$?
echo "guest_socketcan: test_socketcan_vm exited $status after $(( $(date +%s) - start )) s"
exit "$status"
