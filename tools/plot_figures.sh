#!/bin/sh
# The figures of docs/plots.md: tables made by the CLI on shipped cases, each drawn by `samara plot`'s
# defaults (no option but --out and --dpi). Run from the repository root:
#     sh tools/plot_figures.sh [SAMARA]          # SAMARA: the command (default: samara on the PATH)
set -e
S=${1:-samara}
T=$(mktemp -d)
F=docs/figures/plots
mkdir -p $F
$S continue cases/seed001/acer_palmatum_printed.yaml --param mass --to "0.45 g" --out $T/mass.csv -q >/dev/null
$S plot $T/mass.csv --out $F/continue.png --dpi 110
$S spin cases/seed001/acer_palmatum_printed.yaml --range "1:300 rad/s" --out $T/spin.csv -q >/dev/null || true  # stops at a bound: exit 3
$S plot $T/spin.csv --out $F/spin.png --dpi 110
$S sweep cases/seed001/acer_palmatum_printed.yaml --grid "mass=0.30 g:0.45 g:16" --grid "span=30 mm:45 mm:3" \
    --out $T/sweep.parquet -q >/dev/null || true                                                   # failed points: exit 3
$S plot $T/sweep.parquet --out $F/sweep.png --dpi 110
$S simulate cases/samara_drop/acer_palmatum.yaml --t-end "3 s" --out $T/drop.parquet -q >/dev/null
$S plot $T/drop.parquet --out $F/simulate.png --dpi 110
$S coefficients cases/spinning_airplane/model_a_tail3.yaml --alpha "30 deg:80 deg:11" --omega=-0.9:0.9:19 \
    --out $T/coefficients.parquet -q >/dev/null
$S plot $T/coefficients.parquet --out $F/coefficients.png --dpi 110
$S uncertainty cases/seed001/acer_palmatum_printed.yaml --range mass="0.33:0.38 g" \
    --range air_density="1.1:1.3 kg/m^3" --samples 50 --samples-table $T/samples.csv -q >/dev/null || true
$S plot $T/samples.csv --out $F/samples.png --dpi 110
$S track --front cases/seed002/rendered_drop/front.avi --bottom cases/seed002/rendered_drop/bottom.avi --fps 300 \
    --scale "0.5 mm" --out $T/track.csv -q >/dev/null
$S plot $T/track.csv --out $F/track.png --dpi 110
$S plot cases/seed001/acer_palmatum_printed_flexible.yaml --out $F/solution.png --dpi 110
rm -rf $T
