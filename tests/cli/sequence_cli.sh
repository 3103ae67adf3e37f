# guidepath sequence: outputs and bad input (issue 2).
. "$(dirname "$0")/lib.sh"

expect 0 '^000100110101111$' -- sequence --order 4 --bits
expect 0 '0x1053 = x\^12\+x\^6\+x\^4\+x\+1' -- sequence --order 12
expect 0 '"polynomial":"0x1002d"' -- sequence --order 16 --json
expect 0 '^16$' -- sequence --order 8 --count
expect 0 '"expected":18' -- sequence --order 7 --count --json
expect 0 '^0x25  x\^5\+x\^2\+1' -- sequence --order 5 --list
expect 0 '^0x13' -- sequence --order 4 --list --limit 1
expect 0 '^000000000001$' -- sequence --order 12 --window-at 0
expect 0 '^0$' -- sequence --order 12 --index-of 000000000001
expect 0 '"index":0' -- sequence --order 8 --index-of HHHHHHHE --json --method milestone --milestone-every 16
expect 0 'is primitive' -- sequence --check 0x13
expect 1 'reducible' -- sequence --check 0x12
expect 1 'order 5' -- sequence --check 0x1f
expect 0 'x\^4\+x\^3\+1 is primitive' -- sequence --order 4 --poly 0x19 --check
expect 1 'order 5' -- sequence --order 4 --poly 0x1f --check
expect 0 'x\^12\+x\^6\+x\^4\+x\+1 is primitive' -- sequence --order 12 --check
expect 2 'give --order N or --poly MASK' -- sequence --check
expect 0 'Examples' -- sequence --help

# Round trip at every method.
W=$("$GP" sequence --order 16 --window-at 40000)
for m in table milestone serial dlog; do
  expect 0 '^40000$' -- sequence --order 16 --index-of "$W" --method "$m"
done
W=$("$GP" sequence --order 63 --window-at 9000000000000000000)
expect 0 '^9000000000000000000$' -- sequence --order 63 --index-of "$W"

# Window distance profile (DESIGN "Trust" table) and the best polynomial for k.
expect 0 '^d\(18\) = 2$' -- sequence --order 12 --profile 12,18,30
expect 0 '"d":\[1,2,6\]' -- sequence --order 12 --profile 12,18,30 --json
expect 0 'default 0x1053: 1 2 3 3' -- sequence --order 12 --best-for 16
expect 2 '--profile: k = 5 must be between' -- sequence --order 12 --profile 5
expect 2 '--best-for: the profile search' -- sequence --order 20 --best-for 30

# Bad input: exit 2, one line naming the flag.
expect 2 '--order: order 70 is out of range' -- sequence --order 70
expect 2 '--poly: polynomial 0x12 is not primitive' -- sequence --poly 0x12
expect 2 '--index-of: the all-zero window' -- sequence --order 4 --index-of 0000
expect 2 "--index-of: window '01x1' has 'x' at position 3" -- sequence --order 4 --index-of 01x1
expect 2 '--index-of: .* has 5 bits but order 4' -- sequence --order 4 --index-of 00011
expect 2 '--poly: 0x1053 has degree 12 but --order is 8' -- sequence --order 8 --poly 0x1053
expect 2 '--window-at: index 15 is beyond the period' -- sequence --order 4 --window-at 15
expect 2 '--method: unknown method' -- sequence --order 4 --index-of 0001 --method fast
expect 2 'give --order N' -- sequence
expect 2 'not expected' -- sequence --bogus
expect 2 'Could not convert' -- sequence --order abc
expect 2 'discrete log for order 61 is not available' -- sequence --order 61 --index-of "$(printf '0%.0s' $(seq 60))1"
expect 2 'A subcommand is required|subcommand' --
finish
