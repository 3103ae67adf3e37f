"""Replaces one generated section of bench/RESULTS.md (between
<!-- NAME:begin ... --> and <!-- NAME:end -->) with the text of FILE, or
appends it. Usage: python3 bench/splice_section.py NAME FILE [RESULTS]"""
import os
import re
import sys

name, sec_file = sys.argv[1], sys.argv[2]
out = sys.argv[3] if len(sys.argv) > 3 else "bench/RESULTS.md"
sec = open(sec_file).read()
text = open(out).read() if os.path.exists(out) else "# Benchmark results\n"
pat = re.compile(r"<!-- " + re.escape(name) + r":begin.*?<!-- " + re.escape(name) + r":end -->\n?", re.S)
text = pat.sub(lambda m: sec, text) if pat.search(text) else text.rstrip("\n") + "\n\n" + sec
open(out + ".tmp", "w").write(text)
os.replace(out + ".tmp", out)
