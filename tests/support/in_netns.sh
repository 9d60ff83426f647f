#!/usr/bin/env bash
# Runs a command in a private network namespace with only a loopback device, brought up with a
# route for 224.0.0.0/4, so LCM's UDP multicast stays inside it (the tests' rule: multicast only
# in a private namespace or memq://).
#   usage: in_netns.sh <program> [args...]
# Exit 77 (ctest SKIP_RETURN_CODE) with the reason when no namespace can be made here;
# otherwise the program's exit status.
set -u
SKIP=77
if ! command -v unshare >/dev/null || ! command -v ip >/dev/null; then
  echo "SKIPPED: needs unshare (util-linux) and ip (iproute2)"; exit $SKIP
fi
if why=$(unshare -n true 2>&1); then
  ns=(unshare -n)
elif unshare -rn true 2>/dev/null; then
  ns=(unshare -rn)
else
  echo "SKIPPED: cannot make a network namespace (unshare -n: ${why:-failed}; needs root or" \
       "CAP_SYS_ADMIN, or unprivileged user namespaces)"
  exit $SKIP
fi
exec "${ns[@]}" bash -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 90; exec "$@"' \
  in_netns "$@"
