#!/usr/bin/env bash
# A network between the browser and the demo's server, for bench/demo_load.mjs: a network namespace
# (fhf-netem, address 10.77.0.2) joined to this one (10.77.0.1) by a veth pair, each direction shaped
# to RATE Mbit/s by a token bucket (tc's tbf; this machine's kernel has no netem, so no added delay:
# the round trip stays the veth's, well under a millisecond, a LAN rather than the internet). Real TCP
# over a real link, unlike Chromium's DevTools throttling, which shapes each request on its own and
# stalled small responses behind the wasm for seconds in a probe here. Needs root (ip netns, tc:
# Debian's iproute2). The server and the browser still share this machine's cores.
#   bash bench/netem.sh up [RATE_MBIT]   (default 100; up again replaces the link)
#   bash bench/netem.sh down
#   FHF_BENCH_NETNS=fhf-netem node bench/demo_load.mjs DIR ...   (serves each DIR from 10.77.0.2)
set -euo pipefail
NS=fhf-netem
HOST_IF=fhf-netem0
NS_IF=fhf-netem1

down() {
  ip link del "$HOST_IF" 2>/dev/null || true
  ip netns del "$NS" 2>/dev/null || true
}

case "${1:-}" in
  up)
    rate="${2:-100}"
    [[ "$rate" =~ ^[0-9]+([.][0-9]+)?$ ]] || {
      echo "usage: bash bench/netem.sh up [RATE_MBIT] (a number)" >&2
      exit 2
    }
    down
    ip netns add "$NS"
    ip link add "$HOST_IF" type veth peer name "$NS_IF"
    ip link set "$NS_IF" netns "$NS"
    ip addr add 10.77.0.1/24 dev "$HOST_IF"
    ip link set "$HOST_IF" up
    ip netns exec "$NS" ip addr add 10.77.0.2/24 dev "$NS_IF"
    ip netns exec "$NS" ip link set "$NS_IF" up
    ip netns exec "$NS" ip link set lo up
    # a 64 kB bucket (bursts of a few dozen packets) and up to 50 ms of queue, as a home router's
    tc qdisc add dev "$HOST_IF" root tbf rate "${rate}mbit" burst 64kb latency 50ms
    ip netns exec "$NS" tc qdisc add dev "$NS_IF" root tbf rate "${rate}mbit" burst 64kb latency 50ms
    echo "[netem] $NS at 10.77.0.2: ${rate} Mbit/s each way"
    ;;
  down)
    down
    echo "[netem] removed"
    ;;
  *)
    echo "usage: bash bench/netem.sh up [RATE_MBIT] | down" >&2
    exit 2
    ;;
esac
