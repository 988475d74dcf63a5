# Sourced by tests/run. The rustup components the checks use.
for c in rustfmt clippy; do
  if ! rustup component list --installed 2>/dev/null | grep -q "^$c"; then
    echo "== setup: rustup component add $c"
    rustup component add "$c"
  fi
done
unset c
