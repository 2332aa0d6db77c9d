# Sourced by build-wasm.sh and build-package.sh: from the cargo profile in $profile, sets
# profile_dir (the directory cargo builds it into) and strip (wasm-bindgen's flags for it: the
# shipped profiles go without the name section, 2.3 MB of function names, 0.55 MB gzipped, debug
# information only, as panics keep their messages, and without the producers section).
case "$profile" in
  dev) profile_dir=debug ;;
  *) profile_dir="$profile" ;;
esac
strip=()
case "$profile" in wasm | wasm-small) strip=(--remove-name-section --remove-producers-section) ;; esac
