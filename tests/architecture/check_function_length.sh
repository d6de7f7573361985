#!/bin/sh
# No product function longer than 120 lines (issue #20): scripts/longest_functions.py on the
# tree. First the script itself must see what it is asked to: on a tree of its own it passes a
# 120-line function (a member function, a constructor with initialisers, a lambda inside) and
# fails a 121-line one, naming it.
set -eu
root=$1
script="$root/scripts/longest_functions.py"
limit=120
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# A function whose body, braces included, is $2 lines long, named $1.
write_function() {
  mkdir -p "$scratch/tree/common/src"
  {
    echo "namespace homeward {"
    echo "struct Thing { Thing(int a) : a_(a) {} int a_; };"
    echo "int $1(int x) {  // '{' in a comment"
    echo "  auto f = [](int y) { return y + 1; };"
    i=3
    while [ "$i" -lt "$2" ]; do
      echo "  x = f(x); /* } */ const char* s = \"}\"; (void)s;"
      i=$((i + 1))
    done
    echo "}"
    echo "}  // namespace homeward"
  } > "$scratch/tree/common/src/$1.cpp"
}

write_function at_the_limit "$limit"
python3 "$script" --root "$scratch/tree" --limit "$limit" > /dev/null || {
  echo "FAIL: a $limit-line function was refused"
  exit 1
}
write_function over_the_limit $((limit + 1))
if python3 "$script" --root "$scratch/tree" --limit "$limit" 2> "$scratch/err" > /dev/null; then
  echo "FAIL: a $((limit + 1))-line function passed"
  exit 1
fi
grep -q "over_the_limit: $((limit + 1)) lines" "$scratch/err" || {
  echo "FAIL: the refusal does not name the function and its length:"
  cat "$scratch/err"
  exit 1
}

python3 "$script" --root "$root" --limit "$limit" --top 5
