#!/usr/bin/env bash
# Instructions per DroneCAN operation, counted by callgrind (the figure that does not depend on
# how busy the shared, virtual machine is), beside libcanard's for the same jobs.
#   tools/scripts/count-can-instructions.sh            # release preset, 20000 calls each
#   N=50000 PRESET=ci tools/scripts/count-can-instructions.sh
# Counts, inside one non-inlined function each (benchmarks/can_count.cpp):
#   solution-rx    reassemble one 5-frame uavcan.equipment.ahrs.Solution and decode it
#   solution-node  the same through ControllerNode::on_frame, with the AHRS parser
#   raw-tx         encode one 4-ESC uavcan.equipment.esc.RawCommand and queue it; the bus pops it
#   guard-tx       the SocketCAN driver's transmit guard on the 5 frames of one transfer
# libcanard (v0, gcc -O2, measured the same way on this machine class; see issue 4): 7,819
# instructions to reassemble and decode one Solution, 1,069 to encode and queue one RawCommand.
set -euo pipefail
who=count-can-instructions
target=lqdg-can-count
# shellcheck source=tools/scripts/callgrind-count.sh
source "$(dirname "${BASH_SOURCE[0]}")/callgrind-count.sh"
per_call() { awk -v a="$1" -v n="$n" 'BEGIN { printf "%.0f", a / n }'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.0f %%", 100 * a / b }'; }

rx=$(per_call "$(count solution-rx)")
node=$(per_call "$(count solution-node)")
tx=$(per_call "$(count raw-tx)")
guard=$(per_call "$(count guard-tx)")
echo "instructions per operation (callgrind, preset $preset, $n each):"
printf '  %-44s %6s   libcanard %6s   %s\n' "ahrs.Solution reassembly + decode (5 frames)" "$rx" 7819 "$(ratio "$rx" 7819)"
printf '  %-44s %6s\n' "  ... through the node, with the AHRS parser" "$node"
printf '  %-44s %6s   libcanard %6s   %s\n' "esc.RawCommand encode + queue (4 ESCs)" "$tx" 1069 "$(ratio "$tx" 1069)"
printf '  %-44s %6s   (%s per frame)\n' "TxGuard::offer, 5-frame transfer (driver TX)" "$guard" \
  "$(awk -v g="$guard" 'BEGIN { printf "%.0f", g / 5 }')"
