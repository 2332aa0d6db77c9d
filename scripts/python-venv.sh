# Sourced by the scripts that keep a Python venv of their own (tests/golden/make_crops.sh and
# make_goldens.sh, models/psi/convert.sh, bench/run.sh): ensure_venv VENV TAG PACKAGE… creates VENV
# with python3 -m venv and pip-installs the packages (pins as given) when VENV/bin/python is missing;
# an existing venv is used as it is (delete it to rebuild). TAG prefixes the one line it prints.
ensure_venv() {
  local venv="$1" tag="$2"
  shift 2
  [ -x "$venv/bin/python" ] && return 0
  echo "[$tag] creating venv $venv ($*)"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "$@"
}
