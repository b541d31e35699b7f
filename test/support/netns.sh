# Sourced (not run) by the tests that send LCM over real UDP multicast, so that nothing leaves the
# test: the calling script is run again inside a private network namespace (unshare -n), where
# only lo exists; lo is brought up with a route for the multicast range, and EXC_UDPM_URL names
# the group the tests use (ttl=0: not even a router would forward it).
#
#   . "$(dirname "$0")/../support/netns.sh"
#   exc_netns_enter sh "$@"   # the script's shell and arguments; exit 77 (CTest's
#                             # SKIP_RETURN_CODE) if no namespace can be made here
#   exc_netns_try sh "$@"     # or: in a namespace if one can be made, else go on without one
#                             # (EXC_IN_NETNS is then unset and the caller picks memq://)
#
# POSIX sh (the scripts run under sh or bash). Needs root or user namespaces for unshare -n.

EXC_UDPM_URL="udpm://239.255.76.67:7667?ttl=0"

exc_netns_lo() {
  ip link set lo up
  ip route add 224.0.0.0/4 dev lo
}

exc_netns_enter() {
  exc_netns_shell=$1
  shift
  if [ "${EXC_IN_NETNS:-}" != 1 ]; then
    if ! unshare -n true 2>/dev/null; then
      echo "SKIP: unshare -n is not permitted here (needs root or user namespaces)"
      exit 77
    fi
    exec unshare -n env EXC_IN_NETNS=1 "$exc_netns_shell" "$0" "$@"
  fi
  exc_netns_lo
}

exc_netns_try() {
  exc_netns_shell=$1
  shift
  if [ "${EXC_IN_NETNS:-}" != 1 ] && unshare -n true 2>/dev/null; then
    exec unshare -n env EXC_IN_NETNS=1 "$exc_netns_shell" "$0" "$@"
  fi
  if [ "${EXC_IN_NETNS:-}" = 1 ]; then exc_netns_lo; fi
}
