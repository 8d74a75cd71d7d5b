#!/usr/bin/env bash
# Smoke-test the built bundle: run its programs as a field office would, with an empty environment (no
# venv, no Python on PATH, only /usr/bin:/bin) on the bundled example project.
#
#     bash packaging/smoke.sh [BUNDLE]        (default dist/planner-gui; after packaging/build.sh)
#
# The export and the window are required once their source (planner_gui/export/excel.py,
# planner_gui/qt/app.py) is in the repository; before that they are reported as skipped.
# Exits non-zero, naming the failed check, on any failure.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUNDLE="$(cd "${1:-$ROOT/dist/planner-gui}" 2>/dev/null && pwd)" \
    || { echo "smoke.sh: FAIL: no bundle at ${1:-$ROOT/dist/planner-gui} (run packaging/build.sh)" >&2; exit 1; }
CLI="$BUNDLE/planner-gui-cli"
GUI="$BUNDLE/planner-gui"
EXAMPLE="$BUNDLE/_internal/resources/examples/gems-1975.json"
TIMEOUT="${SMOKE_TIMEOUT:-120}"

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0
skipped=0

pass() { echo "  ok    $*"; }
skip() { echo "  skip  $*"; skipped=$((skipped + 1)); }
fail() {
    echo "  FAIL  $1" >&2
    if [[ -n "${2:-}" && -s "$2" ]]; then sed 's/^/        | /' "$2" | tail -n 20 >&2; fi
    failures=$((failures + 1))
}

# The bundle alone: no inherited variables, HOME a fresh folder (Qt and fontconfig write caches there).
bare() {
    env -i HOME="$tmp/home" PATH=/usr/bin:/bin LANG=C.UTF-8 QT_QPA_PLATFORM=offscreen \
        timeout "$TIMEOUT" "$@"
}
mkdir -p "$tmp/home"

# A system Python only reads the programs' output here (the bundle never uses it); grep when there is none.
py=""
for candidate in /usr/bin/python3 /bin/python3; do
    if [[ -x "$candidate" ]]; then py="$candidate"; break; fi
done

echo "== smoke test of $BUNDLE"
for program in "$CLI" "$GUI"; do
    [[ -x "$program" ]] || { echo "smoke.sh: FAIL: $program is missing or not executable" >&2; exit 1; }
done
[[ -f "$EXAMPLE" ]] || { echo "smoke.sh: FAIL: the bundled example $EXAMPLE is missing" >&2; exit 1; }

# 0. The folder itself: no broken links (a library left out under a link), none of the Qt modules the
#    spec leaves out (Network, QML/Quick, WebEngine, Designer, Test, Multimedia), no Qt translations.
find "$BUNDLE" -xtype l >"$tmp/dangling.txt"
if [[ -s "$tmp/dangling.txt" ]]; then fail "broken links in the bundle" "$tmp/dangling.txt"; else pass "no broken links"; fi
find "$BUNDLE" \( -iname "*Qt6Network*" -o -iname "*Qt6Qml*" -o -iname "*Qt6Quick*" -o -iname "*Qt6WebEngine*" \
    -o -iname "*Qt6Designer*" -o -iname "*Qt6Test*" -o -iname "*Qt6Multimedia*" -o -iname "*.qm" \) >"$tmp/fat.txt"
if [[ -s "$tmp/fat.txt" ]]; then fail "left-out Qt parts are in the bundle" "$tmp/fat.txt"
else pass "lean: $(du -sh "$BUNDLE" | cut -f1), no QtNetwork, QML/Quick, WebEngine, Designer, Test, translations"; fi

# 1. evaluate --json: parses, 29 scenarios, finite σz.
if bare "$CLI" evaluate "$EXAMPLE" --json >"$tmp/evaluate.json" 2>"$tmp/evaluate.err"; then
    if [[ -n "$py" ]]; then
        if "$py" - "$tmp/evaluate.json" >"$tmp/check.out" 2>&1 <<'EOF'
import json, math, sys
result = json.load(open(sys.argv[1], encoding="utf-8"))
scenarios = result["scenarios"]
assert len(scenarios) == 29, f"{len(scenarios)} scenarios, expected 29"
for s in scenarios:
    assert isinstance(s["mean_sigma_z_m"], float) and math.isfinite(s["mean_sigma_z_m"]), s["name"]
    assert 0 <= s["share_within_requirement"] <= 1, s["name"]
    assert set(s["contributions_m"]) >= {"range", "across", "vertical", "orthogonality"}, s["name"]
print(f"{len(scenarios)} scenarios, first {scenarios[0]['name']!r}: mean σz {scenarios[0]['mean_sigma_z_m']:.1f} m")
EOF
        then pass "evaluate --json: $(cat "$tmp/check.out")"
        else fail "evaluate --json: output is not the expected JSON" "$tmp/check.out"; fi
    else
        count="$(grep -c '"mean_sigma_z_m"' "$tmp/evaluate.json" || true)"
        if [[ "$count" == 29 ]]; then pass "evaluate --json: 29 scenarios (grep)"
        else fail "evaluate --json: $count scenarios, expected 29" "$tmp/evaluate.json"; fi
    fi
else
    fail "evaluate --json exited $?" "$tmp/evaluate.err"
fi

# 2. evaluate as a table.
if bare "$CLI" evaluate "$EXAMPLE" >"$tmp/table.txt" 2>"$tmp/table.err" && grep -q "Mean σz" "$tmp/table.txt"; then
    pass "evaluate (table): $(wc -l <"$tmp/table.txt") lines"
else
    fail "evaluate (table)" "$tmp/table.err"
fi

# 3. reproduce.
if bare "$CLI" reproduce >"$tmp/reproduce.txt" 2>"$tmp/reproduce.err" && grep -q "Table 2" "$tmp/reproduce.txt"; then
    pass "reproduce: $(wc -l <"$tmp/reproduce.txt") lines"
else
    fail "reproduce" "$tmp/reproduce.err"
fi

# 4. Bad input: non-zero, one line, no traceback.
status=0
bare "$CLI" evaluate "$tmp/no-such-project.json" >"$tmp/bad.out" 2>"$tmp/bad.err" || status=$?
if [[ $status -ne 0 && $status -ne 124 && "$(wc -l <"$tmp/bad.err")" -eq 1 ]] && ! grep -q Traceback "$tmp/bad.err"; then
    pass "bad input: exit $status, '$(cat "$tmp/bad.err")'"
else
    fail "bad input: exit $status, expected non-zero with a one-line message" "$tmp/bad.err"
fi

# 5. export: an .xlsx (a zip with a workbook part).
if [[ -f "$ROOT/planner_gui/export/excel.py" ]]; then
    xlsx="$tmp/bid.xlsx"
    if bare "$CLI" export "$EXAMPLE" -o "$xlsx" >"$tmp/export.out" 2>"$tmp/export.err"; then
        if [[ ! -s "$xlsx" ]]; then
            fail "export: no workbook written" "$tmp/export.out"
        elif [[ "$(head -c 2 "$xlsx")" != "PK" ]]; then
            fail "export: $xlsx is not a zip (xlsx) file"
        elif [[ -n "$py" ]] && ! "$py" -c 'import sys, zipfile; names = zipfile.ZipFile(sys.argv[1]).namelist(); sys.exit("xl/workbook.xml" not in names)' "$xlsx"; then
            fail "export: $xlsx has no xl/workbook.xml"
        else
            pass "export: $(stat -c %s "$xlsx") bytes"
        fi
    else
        fail "export exited non-zero" "$tmp/export.err"
    fi
else
    skip "export (planner_gui/export/excel.py is not in the repository yet)"
fi

# 5b. export -o BID.pdf: the proposal (reportlab, no Qt), a PDF of at least the Summary page.
if [[ -f "$ROOT/planner_gui/export/pdf.py" ]]; then
    pdf="$tmp/bid.pdf"
    if bare "$CLI" export "$EXAMPLE" -o "$pdf" >"$tmp/pdf.out" 2>"$tmp/pdf.err"; then
        if [[ ! -s "$pdf" || "$(head -c 5 "$pdf")" != "%PDF-" ]]; then
            fail "export -o bid.pdf: no PDF written" "$tmp/pdf.err"
        elif ! grep -aq "/Type /Page" "$pdf"; then
            fail "export -o bid.pdf: the PDF has no page"
        # Through a file: with pipefail, grep -q closing the pipe early would fail pdftotext (SIGPIPE).
        elif command -v pdftotext >/dev/null 2>&1 && ! { pdftotext "$pdf" "$tmp/pdf.txt" 2>/dev/null \
                && grep -q "Grand total" "$tmp/pdf.txt"; }; then
            fail "export -o bid.pdf: no grand total in the proposal's text"
        else
            pass "export -o bid.pdf: $(stat -c %s "$pdf") bytes"
        fi
    else
        fail "export -o bid.pdf exited non-zero" "$tmp/pdf.err"
    fi
else
    skip "export -o bid.pdf (planner_gui/export/pdf.py is not in the repository yet)"
fi

# A PNG of at least 320 x 200 pixels and 8 kB (an empty or black window compresses to far less).
check_png() {
    local png="$1" what="$2" log="$3"
    if [[ ! -s "$png" ]]; then fail "$what: no PNG written" "$log"; return; fi
    if [[ "$(head -c 8 "$png" | od -An -tx1 | tr -d ' \n')" != "89504e470d0a1a0a" ]]; then
        fail "$what: $png is not a PNG" "$log"; return
    fi
    local size width height
    size="$(stat -c %s "$png")"
    width=$((16#$(od -An -tx1 -j16 -N4 "$png" | tr -d ' \n')))
    height=$((16#$(od -An -tx1 -j20 -N4 "$png" | tr -d ' \n')))
    if (( size < 8000 || width < 320 || height < 200 )); then
        fail "$what: $png is ${width}x${height}, $size bytes: too small to show the window" "$log"; return
    fi
    # Without a font every letter is a box, and the PNG still looks big enough.
    if grep -qE "Fontconfig error|Cannot find font directory|QFontDatabase" "$log"; then
        fail "$what: no usable fonts (apt-get install fontconfig-config fonts-dejavu-core)" "$log"; return
    fi
    pass "$what: ${width}x${height} PNG, $size bytes"
}

# 6. The window, offscreen.
if [[ -f "$ROOT/planner_gui/qt/app.py" ]]; then
    png="$tmp/window.png"
    if bare "$GUI" --screenshot "$png" >"$tmp/gui.out" 2>"$tmp/gui.err"; then
        check_png "$png" "planner-gui --screenshot (offscreen)" "$tmp/gui.err"
        [[ -z "${SMOKE_KEEP_SCREENSHOT:-}" ]] || cp "$png" "$SMOKE_KEEP_SCREENSHOT"
    else
        fail "planner-gui --screenshot (offscreen) exited non-zero" "$tmp/gui.err"
    fi
    # 7. The same on a real X server (Xvfb) through the bundled xcb platform plugin, when there is one.
    if command -v xvfb-run >/dev/null 2>&1; then
        png="$tmp/window-xcb.png"
        if env -i HOME="$tmp/home" PATH=/usr/bin:/bin LANG=C.UTF-8 QT_QPA_PLATFORM=xcb \
            timeout "$TIMEOUT" xvfb-run -a -s "-screen 0 1600x1000x24" "$GUI" --screenshot "$png" \
            >"$tmp/xcb.out" 2>"$tmp/xcb.err"; then
            check_png "$png" "planner-gui --screenshot (xcb on Xvfb)" "$tmp/xcb.err"
        else
            fail "planner-gui --screenshot (xcb on Xvfb) exited non-zero" "$tmp/xcb.err"
        fi
        # The app as a user starts it (no --screenshot): still running after 8 s, nothing on stderr
        # but Qt's notes. timeout's status 124 means it was still up.
        status=0
        env -i HOME="$tmp/home" PATH=/usr/bin:/bin LANG=C.UTF-8 QT_QPA_PLATFORM=xcb \
            xvfb-run -a -s "-screen 0 1600x1000x24" timeout 8 "$GUI" >"$tmp/run.out" 2>"$tmp/run.err" || status=$?
        if [[ $status -eq 124 ]] && ! grep -qE "Traceback|Error" "$tmp/run.err"; then
            pass "planner-gui on Xvfb: the window stays up (stopped after 8 s)"
        else
            fail "planner-gui on Xvfb: exited with $status within 8 s, or printed an error" "$tmp/run.err"
        fi
    else
        skip "the window on Xvfb (no xvfb-run; apt-get install xvfb xauth)"
    fi
else
    skip "planner-gui --screenshot (planner_gui/qt/app.py is not in the repository yet)"
fi

# 7. The located block (pyproj, shapely, GDAL through pyogrio, with the PROJ database and GDAL's data inside
#    the bundle): set the block from the bundled area of interest, then write the lines in every format.
AOI="$BUNDLE/_internal/resources/examples/aoi/block7.kml"
located="$tmp/located.json"
if bare "$CLI" block "$EXAMPLE" --aoi "$AOI" -o "$located" >"$tmp/block.out" 2>"$tmp/block.err"; then
    pass "block: $(cat "$tmp/block.out")"
    for format in geojson kml kmz shp gpkg fgb csv gpx; do
        if bare "$CLI" lines "$located" --scenario 1 -o "$tmp/lines.$format" >"$tmp/lines.out" 2>"$tmp/lines.err" \
            && [[ -s "$tmp/lines.$format" ]]; then
            pass "lines .$format: $(stat -c %s "$tmp/lines.$format") bytes"
        else
            fail "lines .$format" "$tmp/lines.err"
        fi
    done
    if [[ -n "$py" ]] && ! "$py" -c 'import json, sys; f = json.load(open(sys.argv[1]))["features"]; sys.exit(not any(x["properties"]["kind"] == "stereo" for x in f))' "$tmp/lines.geojson"; then
        fail "lines .geojson has no stereo coverage feature"
    fi
else
    fail "block from $AOI" "$tmp/block.err"
fi

# 7b. Terrain (GDAL through rasterio): the bundled terrain example over its ASCII grid, then over the same DEM
#     as a Deflate GeoTIFF; both write σz and mask grids.
TERRAIN="$BUNDLE/_internal/resources/examples/terrain-jacksboro.json"
mkdir -p "$tmp/terrain"
sed "s#\"terrain/jacksboro.asc\"#\"$BUNDLE/_internal/resources/examples/terrain/jacksboro.tif\"#" "$TERRAIN" \
    >"$tmp/terrain/tif.json"
for project in "$TERRAIN" "$tmp/terrain/tif.json"; do
    name="$(basename "$project" .json)"
    if bare "$CLI" terrain "$project" --scenario 4 -o "$tmp/terrain/$name-sigma.asc" --mask "$tmp/terrain/$name-mask.asc" \
        >"$tmp/terrain.out" 2>"$tmp/terrain.err" && [[ -s "$tmp/terrain/$name-mask.asc" ]] \
        && grep -q "layover" "$tmp/terrain.out"; then
        pass "terrain ($name): $(cat "$tmp/terrain.out")"
    else
        fail "terrain ($name)" "$tmp/terrain.err"
    fi
done
# The window over the terrain example: its map evaluated in the window's child process (a frozen program
# starting itself again through multiprocessing's spawn), drawn before the picture is taken.
if [[ -f "$ROOT/planner_gui/qt/app.py" ]]; then
    if bare "$GUI" --screenshot "$tmp/terrain/window.png" "$TERRAIN" >"$tmp/tgui.out" 2>"$tmp/tgui.err" \
        && grep -q "terrain: mean σz" "$tmp/tgui.out"; then
        pass "planner-gui --screenshot of the terrain example: $(grep -o 'terrain: mean σz[^;]*' "$tmp/tgui.out")"
    else
        fail "planner-gui --screenshot of the terrain example (the map from the child process)" "$tmp/tgui.err"
    fi
fi
if bare "$CLI" evaluate "$TERRAIN" --json >"$tmp/terrain.json" 2>"$tmp/terrain.err" \
    && grep -q '"share_layover"' "$tmp/terrain.json"; then
    pass "evaluate --json over the terrain example: terrain figures present"
else
    fail "evaluate --json over the terrain example" "$tmp/terrain.err"
fi
# Terrain of any size (SPEC §19): a 7201 × 7201 VRT (GDAL's gdalbuildvrt, when installed) holding the example's
# tile, more cells than one read takes: read under the block, evaluated, the same cells as the tile.
if command -v gdalbuildvrt >/dev/null 2>&1; then
    tile="$BUNDLE/_internal/resources/examples/terrain/jacksboro.tif"
    gdalbuildvrt -q -te -86.91375 33.232083333333335 -80.91291666666666 39.23291666666667 -tr 0.0008333333333333334 \
        0.0008333333333333334 -vrtnodata -9999 "$tmp/terrain/big.vrt" "$tile"
    sed "s#\"terrain/jacksboro.asc\"#\"$tmp/terrain/big.vrt\"#" "$TERRAIN" >"$tmp/terrain/big.json"
    if bare "$CLI" evaluate "$tmp/terrain/big.json" --json >"$tmp/big.json" 2>"$tmp/big.err" \
        && grep -q '"share_layover"' "$tmp/big.json" \
        && [[ "$(grep -o '"cells": [0-9]*' "$tmp/big.json" | head -1)" == "$(grep -o '"cells": [0-9]*' "$tmp/terrain.json" | head -1)" ]]; then
        pass "evaluate --json over a 7201 × 7201 VRT: $(grep -o '"cells": [0-9]*' "$tmp/big.json" | head -1), as over the tile"
    else
        fail "evaluate --json over a 7201 × 7201 VRT" "$tmp/big.err"
    fi
fi
# Satellites (SPEC §20): the sensor presets and the validation table read from the bundle.
SATELLITE="$BUNDLE/_internal/resources/examples/satellite-stereo.json"
if bare "$CLI" evaluate "$SATELLITE" --json >"$tmp/satellite.json" 2>"$tmp/satellite.err" \
    && grep -q '"point_sigma_z_m"' "$tmp/satellite.json"; then
    pass "evaluate --json of the satellite example: images scenarios from the presets"
else
    fail "evaluate --json of the satellite example" "$tmp/satellite.err"
fi
if bare "$CLI" validate >"$tmp/validate.txt" 2>"$tmp/validate.err" && grep -q "RADARSAT" "$tmp/validate.txt"; then
    pass "validate: $(wc -l <"$tmp/validate.txt") lines"
else
    fail "validate" "$tmp/validate.err"
fi
# The proposal of the terrain example: its terrain page (the map through Pillow, embedded by reportlab).
if bare "$CLI" export "$TERRAIN" -o "$tmp/terrain/bid.pdf" >"$tmp/terrain.out" 2>"$tmp/terrain.err" \
    && { ! command -v pdftotext >/dev/null 2>&1 || { pdftotext "$tmp/terrain/bid.pdf" "$tmp/terrain/bid.txt" \
    && grep -q "Accuracy over the terrain" "$tmp/terrain/bid.txt"; }; }; then
    pass "export -o bid.pdf of the terrain example: $(stat -c %s "$tmp/terrain/bid.pdf") bytes, a terrain page"
else
    fail "export -o bid.pdf of the terrain example" "$tmp/terrain.err"
fi

# 7c. Real GIS files through the bundle's own GDAL (SPEC §18), made here by the system's GDAL tools: the
#     terrain example's DEM as an LZW GeoTIFF and as the SRTM tile N36W085.hgt, its block from a GeoPackage.
gis="$tmp/gis"
mkdir -p "$gis"
if command -v gdal_translate >/dev/null 2>&1 && command -v gdalwarp >/dev/null 2>&1 && command -v ogr2ogr >/dev/null 2>&1; then
    DEM_TIF="$BUNDLE/_internal/resources/examples/terrain/jacksboro.tif"
    gdal_translate -q -co COMPRESS=LZW -co PREDICTOR=2 "$DEM_TIF" "$gis/lzw.tif" \
        && gdalwarp -q -te -85.000416667 35.999583333 -83.999583333 37.000416667 -ts 1201 1201 -r near \
            -dstnodata -32768 -ot Int16 "$DEM_TIF" "$gis/tile.tif" \
        && gdal_translate -q -of SRTMHGT "$gis/tile.tif" "$gis/N36W085.hgt" 2>/dev/null \
        && ogr2ogr -f GPKG "$gis/block7.gpkg" "$BUNDLE/_internal/resources/examples/aoi/block7.geojson" \
        || fail "making the GIS files with GDAL's tools"
    for dem in lzw.tif N36W085.hgt; do
        sed "s#\"terrain/jacksboro.asc\"#\"$gis/$dem\"#" "$TERRAIN" >"$gis/$dem.json"
        if bare "$CLI" terrain "$gis/$dem.json" --scenario 4 -o "$gis/$dem-sigma.tif" >"$tmp/gis.out" 2>"$tmp/gis.err" \
            && [[ -s "$gis/$dem-sigma.tif" ]] && grep -q "layover" "$tmp/gis.out"; then
            pass "terrain over $dem (GeoTIFF out): $(cat "$tmp/gis.out")"
        else
            fail "terrain over $dem" "$tmp/gis.err"
        fi
    done
    if bare "$CLI" block "$EXAMPLE" --aoi "$gis/block7.gpkg" -o "$gis/located.json" >"$tmp/gis.out" 2>"$tmp/gis.err"; then
        pass "block from a GeoPackage: $(cat "$tmp/gis.out")"
    else
        fail "block from a GeoPackage" "$tmp/gis.err"
    fi
else
    skip "real GIS files (no GDAL tools to make them; apt-get install gdal-bin)"
fi

# 8. No network: the bundled programs make no connect/sendto system call to an IPv4 or IPv6 address
#    (tests/packaging/test_no_network.py proves the same for the source, and that the check can fail).
if command -v strace >/dev/null 2>&1 && strace -qq -o /dev/null true 2>/dev/null; then
    traced=("$CLI evaluate $EXAMPLE --json")
    [[ -f "$located" ]] && traced+=("$CLI lines $located -o $tmp/traced.kml")
    traced+=("$CLI terrain $tmp/terrain/tif.json -o $tmp/traced-sigma.asc")
    [[ -f "$gis/lzw.tif.json" ]] && traced+=("$CLI terrain $gis/lzw.tif.json -o $tmp/traced-lzw.tif")
    [[ -f "$gis/N36W085.hgt.json" ]] && traced+=("$CLI terrain $gis/N36W085.hgt.json -o $tmp/traced-hgt.asc")
    [[ -f "$gis/block7.gpkg" ]] && traced+=("$CLI block $EXAMPLE --aoi $gis/block7.gpkg -o $tmp/traced-block.json")
    [[ -f "$ROOT/planner_gui/export/excel.py" ]] && traced+=("$CLI export $EXAMPLE -o $tmp/traced.xlsx")
    [[ -f "$ROOT/planner_gui/export/pdf.py" ]] && traced+=("$CLI export $EXAMPLE -o $tmp/traced.pdf")
    [[ -f "$ROOT/planner_gui/qt/app.py" ]] && traced+=("$GUI --screenshot $tmp/traced.png")
    # The window over a DEM: strace -f follows the child process it evaluates in.
    [[ -f "$ROOT/planner_gui/qt/app.py" ]] && traced+=("$GUI --screenshot $tmp/traced-terrain.png $TERRAIN")
    for command in "${traced[@]}"; do
        # shellcheck disable=SC2086  # the command is split into words on purpose (no spaces in the paths)
        if bare strace -f -qq -e signal=none -e trace=connect,sendto,sendmsg -o "$tmp/strace.log" $command \
            >/dev/null 2>"$tmp/strace.err"; then
            if grep -E "sa_family=AF_INET6?\b" "$tmp/strace.log" >"$tmp/inet.txt"; then
                fail "network: '${command#"$BUNDLE"/}' connected to the network" "$tmp/inet.txt"
            else
                pass "network: no IPv4/IPv6 connect or sendto in '${command#"$BUNDLE"/}'"
            fi
        else
            fail "network: '${command#"$BUNDLE"/}' failed under strace" "$tmp/strace.err"
        fi
    done
else
    skip "network check of the bundle (no usable strace; apt-get install strace)"
fi

if (( failures )); then
    echo "smoke.sh: $failures check(s) FAILED" >&2
    exit 1
fi
echo "smoke.sh: all checks passed ($skipped skipped)"
