# Shared by the benchmark scripts (sourced): `family N` writes the pursuit_di family at
# horizon N into $OUT and prints its path ($here is the checkout).
family() {
  sed -e "s/^horizon = .*/horizon = $1/" -e "s/{N}/$1/g" \
    "$here/problems/scaling/pursuit_di.toml" > "$OUT/pursuit_di_n$1.toml"
  echo "$OUT/pursuit_di_n$1.toml"
}
