#!/usr/bin/env bash
# One CLI style (docs/cli.md): for every binary given and every subcommand its --help
# lists,
#   --help     exits 0, prints "Usage:" and shows the default of every option that
#              takes a value and is not required ("=<default>" in CLI11's layout);
#   --version  exits 0 and prints exactly "<binary> VERSION";
# and an unknown option exits 2 with a message naming it.
#   help_version.sh VERSION BINARY...
set -uo pipefail
version=$1
shift
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# The patterns are matched with bash's own [[ =~ ]] (POSIX extended regular expressions, as
# grep -E), not a grep process per line: with ~1000 help lines the forks took over the
# 120 s timeout on a loaded machine.
re_value_option='^ +(-[a-zA-Z], ?)?--[a-z0-9-]+ [A-Z][A-Z0-9_]*([: =]|$)'
re_default='=[^ ]|REQUIRED|default|empty'
re_option_line='^  (-[a-zA-Z], ?)?--[a-z0-9-]'
re_block_end='^[^ ]|^$'

check_block() {  # check_block WHAT "option line + continuation"
  local what=$1 block=$2
  [ -n "$block" ] || return 0
  [[ $block =~ $re_value_option ]] || return 0  # a flag
  [[ $block =~ $re_default ]] || fail "$what --help: no default shown: '$block'"
}

check() {  # check BINARY [SUBCOMMAND]
  local bin=$1 sub=${2:-} name out rc
  name=$(basename "$bin")
  local what="$name${sub:+ $sub}"
  out=$("$bin" $sub --help 2>&1); rc=$?
  [ $rc -eq 0 ] || fail "$what --help: exit code $rc"
  [[ $out == *"Usage:"* ]] || fail "$what --help: no 'Usage:' line"
  # Option blocks: "  [-x,]--name TYPE..." and its indented continuation lines. A value
  # option must show its default ("=value"), say it in words ("default", "empty") or
  # be REQUIRED.
  local block="" line
  while IFS= read -r line; do
    if [[ $line =~ $re_option_line || $line =~ $re_block_end ]]; then
      check_block "$what" "$block"
      block=""
      [[ $line =~ $re_option_line ]] && block=$line
    elif [ -n "$block" ]; then
      block="$block $line"
    fi
  done <<<"$out"
  check_block "$what" "$block"
  out=$("$bin" $sub --version 2>&1); rc=$?
  [ $rc -eq 0 ] || fail "$what --version: exit code $rc"
  [ "$out" = "$name $version" ] || fail "$what --version: printed '$out', expected '$name $version'"
  out=$("$bin" $sub --no-such-option 2>&1); rc=$?
  [ $rc -eq 2 ] || fail "$what --no-such-option: exit code $rc (expected 2)"
  [[ $out == *"--no-such-option"* ]] || fail "$what --no-such-option: message does not name it: $out"
  echo "ok: $what"
}

for bin in "$@"; do
  check "$bin"
  # Subcommands as listed by --help ("Subcommands:" then "  name  description").
  subs=$("$bin" --help 2>&1 | awk '/^Subcommands:/{s=1; next} s && /^  [a-z]/{print $1} s && /^[^ ]/{s=0}')
  for sub in $subs; do
    check "$bin" "$sub"
  done
done
if [ $failures -gt 0 ]; then
  echo "$failures failure(s)" >&2
  exit 1
fi
