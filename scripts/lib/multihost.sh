# shellcheck shell=bash
# The multi-host demo's nodes on scripts/lib/netns.sh's host namespaces: shared by
# scripts/multihost-demo.sh and tests/multihost/. Source netns.sh first.
#
#   mh_rig_variants SRC_DIR DST_DIR [--encoding raw|jpeg] [--suffix S] [--http-port P]
#                   [--persons N] [--seed N] [--fps N] [--no-tracking]
#       copies capture-a.yaml, capture-b.yaml, inference.yaml (and cyclonedds.xml) with every
#       relative path made absolute; --suffix renames the rigs (capture-aS, capture-bS,
#       multihostS) and the inference node's source.rig references; --http-port moves every
#       node's HTTP endpoint (two daemons in one namespace); --persons/--seed change the
#       synthetic scene of both capture nodes; --no-tracking publishes the raw detections.
#   mh_reference_rig DST_FILE NAME [--fps N] [--no-tracking] [--http-port P]
#       config/examples/demo.yaml as one process (service.role all) on the namespace links
#       (the multihost cyclonedds.xml), rig NAME: the single-host reference of the split rig.
#   mh_node HOST NAME CONFIG LOGDIR     starts `mvpd --config CONFIG` on HOST; pid in MH_LAST_PID
#   mh_wait_file_lines FILE N PID SECONDS NODE_PIDS...
#       waits until FILE has N lines (or PID, the writer, ends); fails when a node dies first
#   mh_status HOST CONFIG RIG SECONDS CHECK_ARGS...
#       gathers statuses on HOST until multihost_check.py status --rig RIG CHECK_ARGS accepts
#       the newest one (printed on stdout), or SECONDS pass (returns 1 with the last reason).

MH_LIB_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
MH_SOURCE_DIR="$(cd "$MH_LIB_DIR/../.." && pwd)"
MH_BUILD_DIR="${MH_BUILD_DIR:-$MH_SOURCE_DIR/build}"
MH_MVPD="${MH_MVPD:-$MH_BUILD_DIR/service/mvpd}"
MH_MVPCTL="${MH_MVPCTL:-$MH_BUILD_DIR/mvpctl/mvpctl}"
MH_PYTHON="${MH_PYTHON:-$(command -v python3 || echo /usr/bin/python3)}"
MH_CHECK=("$MH_PYTHON" "$MH_LIB_DIR/multihost_check.py")

mh_check_binaries() {
  local b
  for b in "$MH_MVPD" "$MH_MVPCTL"; do
    if [[ ! -x "$b" ]]; then
      mh_err "$b is missing: build first (scripts/setup.sh, or MH_BUILD_DIR=<build dir>)"
      return 1
    fi
  done
}

mh_rig_variants() {
  local src="$1" dst="$2" encoding="" suffix="" port="" persons="" seed="" fps="" tracking=1 f
  shift 2
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --encoding) encoding="$2"; shift 2 ;;
      --suffix) suffix="$2"; shift 2 ;;
      --http-port) port="$2"; shift 2 ;;
      --persons) persons="$2"; shift 2 ;;
      --seed) seed="$2"; shift 2 ;;
      --fps) fps="$2"; shift 2 ;;
      --no-tracking) tracking=0; shift ;;
      *) mh_err "mh_rig_variants: unknown option $1"; return 2 ;;
    esac
  done
  src="$(cd "$src" && pwd)"
  local parent
  parent="$(cd "$src/.." && pwd)"
  mkdir -p "$dst"
  cp "$src/cyclonedds.xml" "$dst/"
  for f in capture-a capture-b inference; do
    # ../x -> <examples>/x; cyclonedds.xml stays beside the copy.
    sed -e "s#\\.\\./#${parent}/#g" \
        -e "s#^  name: capture-a\$#  name: capture-a${suffix}#" \
        -e "s#^  name: capture-b\$#  name: capture-b${suffix}#" \
        -e "s#^  name: multihost\$#  name: multihost${suffix}#" \
        -e "s#rig: capture-a,#rig: capture-a${suffix},#" \
        -e "s#rig: capture-b,#rig: capture-b${suffix},#" \
        "$src/$f.yaml" >"$dst/$f.yaml"
    if [[ -n "$encoding" ]]; then
      sed -i -e "s#frames: {encoding: [a-z]*#frames: {encoding: ${encoding}#" "$dst/$f.yaml"
    fi
    [[ -z "$persons" ]] || sed -i -e "s#persons: [0-9]*#persons: ${persons}#g" "$dst/$f.yaml"
    [[ -z "$seed" ]] || sed -i -e "s#seed: [0-9]*#seed: ${seed}#g" "$dst/$f.yaml"
    [[ -z "$fps" ]] || sed -i -e "s#fps: [0-9]*}#fps: ${fps}}#g" "$dst/$f.yaml"
    if [[ -n "$port" ]]; then
      sed -i -e "s#^  role: \([a-z]*\)\$#  role: \\1\\n  http: {listen: \"127.0.0.1:${port}\"}#" \
        "$dst/$f.yaml"
    fi
  done
  if [[ $tracking == 0 ]]; then
    sed -i -e '/^tracking:$/,/^$/d' "$dst/inference.yaml"
    printf 'tracking: {enabled: false}\n' >>"$dst/inference.yaml"
  fi
}

mh_reference_rig() {
  local dst="$1" name="$2" fps="" tracking=1 port=""
  shift 2
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --fps) fps="$2"; shift 2 ;;
      --http-port) port="$2"; shift 2 ;;
      --no-tracking) tracking=0; shift ;;
      *) mh_err "mh_reference_rig: unknown option $1"; return 2 ;;
    esac
  done
  local ex="$MH_SOURCE_DIR/config/examples"
  sed -e "s#^  name: demo\$#  name: ${name}#" \
      -e "s#file: synthetic-5cam.yaml#file: ${ex}/synthetic-5cam.yaml#g" \
      -e "s#^  model_config: models/#  model_config: ${ex}/models/#" \
      -e "s#^  checkpoint: models/#  checkpoint: ${ex}/models/#" \
      -e "s#^  domain: 0\$#  domain: 0\\n  cyclonedds_xml: ${ex}/multihost/cyclonedds.xml#" \
      "$ex/demo.yaml" >"$dst"
  [[ -z "$fps" ]] || sed -i -e "s#fps: [0-9]*}#fps: ${fps}}#g" "$dst"
  [[ -z "$port" ]] || sed -i -e "s#^service:\$#service:\\n  http: {listen: \"127.0.0.1:${port}\"}#" "$dst"
  if [[ $tracking == 0 ]]; then
    sed -i -e '/^tracking:$/,/^$/d' "$dst"
    printf 'tracking: {enabled: false}\n' >>"$dst"
  fi
}

mh_node() {
  local host="$1" name="$2" config="$3" logdir="$4"
  mh_spawn "$host" "$logdir/$name.log" "$MH_MVPD" --config "$config"
}

# Prints the last lines of a node's log, for failure messages.
mh_log_tail() {
  local log="$1"
  [[ -f "$log" ]] && sed -e 's/^/    /' < <(tail -n 15 "$log") >&2
  return 0
}

mh_wait_file_lines() {
  local file="$1" want="$2" writer="$3" seconds="$4" node have=0
  shift 4
  local deadline=$((SECONDS + seconds))
  while ((SECONDS < deadline)); do
    have=$( (grep -c . "$file" 2>/dev/null) || true)
    ((have >= want)) && return 0
    for node in "$@"; do
      if ! mh_running "${node%%:*}"; then
        mh_err "node ${node#*:} (pid ${node%%:*}) died before $want frames arrived"
        return 1
      fi
    done
    if ! mh_running "$writer"; then
      have=$( (grep -c . "$file" 2>/dev/null) || true)
      ((have >= want)) && return 0
      mh_err "the subscriber ended with $have of $want frames in $file"
      return 1
    fi
    sleep 0.3
  done
  mh_err "$have of $want frames in $file after ${seconds} s"
  return 1
}

mh_status() {
  local host="$1" config="$2" rig="$3" seconds="$4" tmp out
  shift 4
  tmp="$(mktemp)"
  local deadline=$((SECONDS + seconds)) rc=1
  while ((SECONDS < deadline)); do
    # Statuses come every service.metrics_interval_s (2 s) from each node on the domain.
    mh_exec "$host" "$MH_MVPCTL" echo --status --json --count 6 --timeout 5 --config "$config" \
      >"$tmp" 2>/dev/null || true
    if out="$("${MH_CHECK[@]}" status --rig "$rig" "$@" <"$tmp" 2>"$tmp.err")"; then
      rc=0
      echo "$out"
      break
    fi
  done
  [[ $rc == 0 ]] || mh_err "status after ${seconds} s: $(cat "$tmp.err")"
  rm -f "$tmp" "$tmp.err"
  return $rc
}
