#!/bin/sh
# Each packet-kernel object (intersect_packet_<isa>.cpp.o, compiled with that instruction set's
# -m flags) must define exactly two external symbols, its own kernels (intersect_packet8 and
# region_may_hit8). Any other (an inline
# function the compiler did not inline) could be the copy the linker keeps for every caller,
# and would then run AVX-512 instructions on a CPU without them.
# Usage: check_packet_objects.sh "<object>;<object>;..."   (the target's object list)
set -eu
found=0
for obj in $(echo "$1" | tr ';' ' '); do
  case "$obj" in *intersect_packet_*.o) ;; *) continue ;; esac
  isa=$(basename "$obj" | sed 's/^intersect_packet_\(.*\)\.cpp\.o$/\1/')
  symbols=$(nm --defined-only --extern-only -C "$obj" | awk '{ $1 = ""; $2 = ""; print }')
  count=$(printf '%s\n' "$symbols" | grep -c .)
  if [ "$count" -ne 2 ] || ! printf '%s\n' "$symbols" | grep -q "packet_isa::$isa::intersect_packet8" ||
    ! printf '%s\n' "$symbols" | grep -q "packet_isa::$isa::region_may_hit8"; then
    echo "$obj defines other external symbols than its kernel:"
    printf '%s\n' "$symbols"
    exit 1
  fi
  echo "$isa: only packet_isa::$isa::intersect_packet8 and region_may_hit8"
  found=$((found + 1))
done
[ "$found" -eq 3 ] || { echo "expected 3 packet-kernel objects, found $found"; exit 1; }
