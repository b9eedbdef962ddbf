# Helpers the comparison scripts share (sourced, not run).

# A key of a render's stats (dotted for nested keys), "%g"-formatted; with a third argument, that
# many decimals.
stat() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); v=d
for k in sys.argv[2].split("."): v=v[k]
print(("%%.%df" % int(sys.argv[3])) % v if len(sys.argv) > 3 else v)' "$@"; }

# The commit, the date and the machine, for a table's first line.
machine() { echo "tetvr $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs))"; }

# Whether frame time $1 beats the best so far, $2 (none yet: empty).
faster() { [ -z "$2" ] || python3 -c "import sys; sys.exit(not float(sys.argv[1]) < float(sys.argv[2]))" "$1" "$2"; }

# The render arguments of a scene "name|file|extra flags" (no file: the default scene), in `input`.
scene_input() {
  IFS='|' read -r name file extra <<<"$1"
  input=()
  [ -n "$file" ] && input=("$file")
  # shellcheck disable=SC2206
  [ -n "$extra" ] && input+=($extra)
  return 0
}
