#!/usr/bin/env bash
# Writes tests/fuzz/corpus/<target>/ from real files: plans, an episodes file, two runs (a
# shortest-path one and one with belief maps), the shipped model files' headers. Long files
# are cut to their first lines or steps, so that the fuzzers' inputs stay small and fast.
# Usage: tests/fuzz/make_seeds.sh [path/to/unscene]   (default build/bin/unscene)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
bin="$(realpath "${1:-$root/build/bin/unscene}")"
corpus="$root/tests/fuzz/corpus"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"

"$bin" houses --split val --count 2 --seed 5 --out houses > /dev/null
"$bin" episodes --houses houses --split val --count 4 --seed 2 --out val.json.gz > /dev/null
"$bin" run --houses houses --episodes val.json.gz --agent shortest-path --max-episodes 2 \
  --out oracle > /dev/null 2>&1
"$bin" run --houses houses --episodes val.json.gz --agent mapgen+pointpred+pointnav --nav oracle \
  --resolution 64 --max-episodes 1 --out mapper > /dev/null 2>&1

rm -rf "$corpus"
for t in plan episodes_json episodes_gzip episode_record steps metrics run summary beliefs \
  model_header; do
  mkdir -p "$corpus/$t"
done
i=0
for plan in houses/*.house.json "$root/tests/data/golden_house.house.json"; do
  cp "$plan" "$corpus/plan/plan-$i.house.json"
  i=$((i + 1))
done
cp val.json.gz "$corpus/episodes_gzip/val.json.gz"
gzip -dc val.json.gz > "$corpus/episodes_json/val.json"
for r in oracle mapper; do
  cp "$r/run.json" "$corpus/run/$r.run.json"
  cp "$r/summary.json" "$corpus/summary/$r.summary.json"
  cp "$r/metrics.jsonl" "$corpus/metrics/$r.metrics.jsonl"
  cp "$r/episodes/0/metrics.json" "$corpus/metrics/$r.metrics.json"
  cp "$r/episodes/0/episode.json" "$corpus/episode_record/$r.episode.json"
  head -n 6 "$r/episodes/0/steps.jsonl" > "$corpus/steps/$r.steps.jsonl"
done
python3 - "$corpus" mapper/episodes/0/beliefs.bin "$root"/assets/models/*.pt <<'PY'
import re, struct, sys, zipfile, pathlib
corpus, beliefs, models = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3:]
# beliefs.bin: magic, version, step count, then per step size, length, deflated planes.
data = open(beliefs, "rb").read()
at, steps = 12, []
count = struct.unpack_from("<I", data, 8)[0]
for _ in range(count):
    size = struct.unpack_from("<I", data, at)[0]
    if size == 0:
        steps.append(data[at:at + 4]); at += 4; continue
    length = struct.unpack_from("<I", data, at + 4)[0]
    steps.append(data[at:at + 8 + length]); at += 8 + length
for n in (1, 2):
    (corpus / "beliefs" / f"mapper-{n}.beliefs.bin").write_bytes(
        data[:8] + struct.pack("<I", n) + b"".join(steps[:n]))
# A model file's header: the kind and the config strings of the archive's data.pkl.
for model in models:
    archive = zipfile.ZipFile(model)
    pickle = next(archive.read(n) for n in archive.namelist() if n.endswith("data.pkl"))
    def string_after(key):
        m = re.search(rb"X\x04\x00\x00\x00kind" if key == "kind" else rb"X\x06\x00\x00\x00config",
                      pickle)
        at = pickle.index(b"X", m.end())  # the value follows the key's memo
        length = struct.unpack_from("<I", pickle, at + 1)[0]
        return pickle[at + 5:at + 5 + length]
    name = pathlib.Path(model).stem
    (corpus / "model_header" / f"{name}.header").write_bytes(
        string_after("kind") + b"\n" + string_after("config"))
PY
ls -R "$corpus" | head -60
