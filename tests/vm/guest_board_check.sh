# In the VM (tests/vm/vm-run.sh, /opt/lqdg): tools/board-check, cyclictest beside lqdg-fw
# --sim-rig on the guest kernel, with bash and cyclictest copied in from the host.
# BOARD_CHECK_SECONDS is set by the caller's environment file if present (default 20).
seconds=20
[ -f ./board-check.env ] && . ./board-check.env
./bash ./board-check --fw ./lqdg-fw --cyclictest ./cyclictest --config ./rig.toml \
  --duration "$seconds"
