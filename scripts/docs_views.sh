#!/usr/bin/env bash
# Renders the example views shown in docs/RENDERING.md (docs/views/*.png).
set -euo pipefail
cd "$(dirname "$0")/.."
GP=./build/src/app/guidepath
mkdir -p out/docs docs/views
$GP gen examples/warehouse.json -o out/docs/wh -q > /dev/null
L=out/docs/wh/layout.json
C=examples/cameras/forward_small.json
P="route=main,s=9400"
r() { name=$1; shift; $GP render --layout $L --camera $C --pose "$P" -o docs/views/$name.png "$@" > /dev/null; }
r clean
r clutter --clutter
r blur_noise --clutter --blur 1.5 --noise 6
r shadows_gradient --clutter --shadows 3 --gradient 0.5 --vignetting 0.4
r occlusion --clutter --occlusion 0.3
r damage_dirt --clutter --damage 0.1 --dirt 2
r wear_specular --clutter --wear 0.7 --specular 120 --specular-radius-px 50
r jpeg --clutter --jpeg 15 --gain 1.3 --gamma 1.4
r motion --clutter --motion-blur 10 --motion-blur-deg 90
r bump_ramp --clutter --bump route=main,s=9900,height=25,radius=250 --ramp route=main,s=10300,grade=8
$GP render --layout $L --camera examples/cameras/head.json --pose route=main,s=500 -o docs/views/head.png --noise 3 > /dev/null
echo "wrote docs/views/*.png"
