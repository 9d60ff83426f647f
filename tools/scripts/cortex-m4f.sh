#!/usr/bin/env bash
# cortex-m4f.sh: the float core for a Cortex-M4F microcontroller (docs/firmware.md
# "Cortex-M4F"): compiles tests/cross/core_m4f.cpp — ControlLoop<float>, the DroneCAN
# ControllerNode<float> (frame receiver, AHRS parser, ESC tracker, RawCommand encoder, transmit
# queue) and the AhrsSolution encoder, in static storage — with arm-none-eabi-g++ for
# cortex-m4 with its single-precision FPU, links it against newlib-nano with unused sections
# dropped, and prints the size report (text/data/bss) of the object and of the linked image,
# the largest functions, and any double-precision or heap routine the image pulls in.
#
#   tools/scripts/cortex-m4f.sh [--out DIR] [--top N]
#     --out DIR  where the object, the image and its map go (default build/cortex-m4f)
#     --top N    how many of the largest symbols to list (default 12)
#
# Flags: -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -fno-exceptions -fno-rtti
# -O2 -ffunction-sections -fdata-sections, the project's warnings as errors; Eigen from the
# host (header-only). Needs the Debian packages gcc-arm-none-eabi and
# libstdc++-arm-none-eabi-newlib (about 2.4 GB installed, so not in the default lists:
# `tools/quickstart m4f` installs them). Run by hand, not in CI.
#
# Exit status: 0 compiled, linked, reported; 1 the compile or link failed (the compiler's
# messages on stderr); 2 usage, or the toolchain is missing.
set -euo pipefail

usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
usage_error() { echo "cortex-m4f: $*" >&2; echo "try: $0 --help" >&2; exit 2; }
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
out=$src/build/cortex-m4f top=12
while (($#)); do
  case $1 in
    -h | --help) usage; exit 0 ;;
    --out) [[ $# -ge 2 && -n $2 ]] || usage_error "--out needs a value"; out=$2; shift 2 ;;
    --top) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]{0,2}$ ]] || usage_error "--top needs 1..999"; top=$2; shift 2 ;;
    *) usage_error "unknown argument: $1" ;;
  esac
done
for t in arm-none-eabi-g++ arm-none-eabi-size arm-none-eabi-nm; do
  command -v $t >/dev/null ||
    { echo "cortex-m4f: $t is missing (tools/quickstart m4f, or apt-get install gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib)" >&2; exit 2; }
done
eigen=/usr/include/eigen3
[[ -d $eigen/Eigen ]] || { echo "cortex-m4f: Eigen is missing (apt-get install libeigen3-dev)" >&2; exit 2; }
mkdir -p "$out"

cpu=(-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
cxxflags=(-std=c++20 "${cpu[@]}" -fno-exceptions -fno-rtti -O2 -ffunction-sections
          -fdata-sections -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
          -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wdouble-promotion -Wformat=2
          -Wimplicit-fallthrough -Werror -DEIGEN_NO_DEBUG -I"$src/include" -isystem "$eigen")
obj=$out/core_m4f.o elf=$out/core_m4f.elf
echo "cortex-m4f: $(arm-none-eabi-g++ --version | head -n1)"
echo "cortex-m4f: compiling tests/cross/core_m4f.cpp (${cpu[*]} -fno-exceptions -fno-rtti -O2)"
arm-none-eabi-g++ "${cxxflags[@]}" -c "$src/tests/cross/core_m4f.cpp" -o "$obj" || exit 1
echo "cortex-m4f: linking against newlib-nano (--specs=nano.specs --specs=nosys.specs --gc-sections)"
arm-none-eabi-g++ "${cpu[@]}" -fno-exceptions -fno-rtti --specs=nano.specs --specs=nosys.specs \
  -Wl,--gc-sections -Wl,-Map="$out/core_m4f.map" "$obj" -o "$elf" || exit 1

echo
echo "size (bytes; text = code and constants in flash, data = initialised RAM also in flash,"
echo "bss = zeroed RAM):"
arm-none-eabi-size "$obj" "$elf" | sed -e "s|$out/||"
echo
echo "largest symbols of the image (T/W code, B/D RAM):"
arm-none-eabi-nm --size-sort -S -C -t d "$elf" | tail -n "$top" |
  awk '{ size = $2 + 0; $1 = ""; $2 = ""; printf "%8d %s\n", size, substr($0, 3) }'
echo
# The M4F's FPU is single precision: a double operation is a software routine (__aeabi_d*).
dbl=$(arm-none-eabi-nm "$elf" | awk '$3 ~ /^__aeabi_(d|f2d)/ { print $3 }' | sort | tr '\n' ' ')
heap=$(arm-none-eabi-nm "$elf" | awk '$3 ~ /^(_?malloc|_?free|_sbrk|_malloc_r)$/ { print $3 }' | sort | tr '\n' ' ')
echo "double-precision routines linked: ${dbl:-none}"
echo "heap routines linked: ${heap:-none}"
echo "cortex-m4f: object $obj, image $elf, map $out/core_m4f.map"
