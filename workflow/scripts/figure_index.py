"""Snakemake adapter: results/<preset>/figures/README.md, the index of the figures: for each, the
paper's figure number, its caption (workflow/report/figNN.rst), its inputs, its files and its
source data (figNN_<name>.data.csv, read with pandas.read_csv(path, comment="#"))."""
import sys
from pathlib import Path

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

sm = snakemake  # noqa: F821
captions = {Path(p).stem[3:]: " ".join(Path(p).read_text().split()) for p in sm.input.captions}
lines = [f"# Figures of the `{sm.params.preset}` preset", "",
         "Each figure is drawn by `chuteflow.figures.<module>` from the tables listed, in the "
         "style of the config's `figures` section. Beside it, `<figure>.data.csv` holds every "
         "number its panels show (columns: panel, axis labels, series, kind, x, y and the ends "
         "of error bars; `#` lines give the caption, the chuteflow version, the inputs and the "
         "runs with their configuration hashes): read it with "
         "`pandas.read_csv(path, comment=\"#\")`.", ""]
results = str(Path(sm.output[0]).parent.parent) + "/"  # results/<preset>/, from figures/README.md
for num, f in sorted(sm.params.figures.items()):
    rel = [p[len(results):] if p.startswith(results) else p for p in f["inputs"]]
    shown = rel if len(rel) <= 4 else rel[:3] + [f"… ({len(rel)} files)"]
    data = [n for n in f["files"] if n.endswith(".data.csv")]
    lines += [f"## Fig. {int(num)}: `{f['module']}`", "", captions.get(num, ""), "",
              "- files: " + ", ".join(f"`{n}`" for n in f["files"] if n not in data),
              "- source data: " + ", ".join(f"`{n}`" for n in data),
              "- inputs: " + (", ".join(f"`{p}`" for p in shown) if shown else "none (analytic)"),
              ""]
Path(sm.output[0]).write_text("\n".join(lines))
print(f"{sm.output[0]}: {len(sm.params.figures)} figures")
