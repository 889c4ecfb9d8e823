# Sourced by the benchmark scripts: pinned_venv DIR REQUIREMENTS makes (or
# brings up to date) a virtual environment with exactly those pinned
# packages; it is reinstalled only when the requirements file changes.
pinned_venv() {
  local venv=$1 requirements=$2
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
  if ! cmp -s "$requirements" "$venv/.requirements"; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$requirements"
    cp "$requirements" "$venv/.requirements"
  fi
}
