# slipcast — every target runs on Debian's python3 (YADE's interpreter).
PY      := /usr/bin/python3
PYTEST  := $(PY) -m pytest
APT_PKGS := yade python3-numpy python3-pandas python3-matplotlib python3-scipy python3-pytest python3-distributed
STAMP   := .setup.stamp
PRESET  ?= quick
OUT     ?= out
TABLE   ?= sweeps/tension_sigma.table
# the bond set calibrated at the tiny preset: the effect library's, the example's and the demo's
LIBRARY_PARAMS ?= calibration/params/scfs_tiny_fit.json

.PHONY: setup test test-fast validate demo example-campaign loop-check loop-check-split pack calibration-tests signature ratecheck cut bench sweep calibrate calibrate-tiny clean timestep-study paper-cut paper-cut-save effect-library baseline-library edge60-library library24 library24-check scale-check loop-check-asinh loop-check-hybrid loop-check-hybrid3 loop-check-shrunk24-test loop-check-shrunk24 baseline72-library loop-check-b72-test loop-check-b72-gated loop-check-below-test loop-check-defaults flank-check flank-check-long wear-long-library loop-check-wear-long

setup: $(STAMP)
$(STAMP):
	@if dpkg -s $(APT_PKGS) >/dev/null 2>&1; then echo "setup: Debian packages present"; \
	else apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $(APT_PKGS); fi
	@$(PY) -c "import yade, numpy, pandas, scipy, matplotlib, pytest" 2>/dev/null || \
	  PYTHONPATH=$$(ls -d /usr/lib/*/yade-double/py | head -1) $(PY) -c "import yade, numpy, pandas, scipy, matplotlib, pytest"
	@touch $(STAMP)

# the unit and smoke layers (pytest.ini); the slowest ten tests printed
test: setup
	$(PYTEST) -q --durations=10 -m "unit or smoke" tests

# the unit layer alone (no YADE)
test-fast: setup
	$(PYTEST) -q -m unit tests

# the seed-split null drawn at random (--null random_halves) and the baseline extension a library
# names (cutting/libraries/tiny24/baseline_extension.json) became the loop's defaults after
# tests 17 and 18 (docs/preregistered.md); the targets of the tables made before them pass the
# settings those tables were made with, so they re-make them (and keep their stored results)
BEFORE_T18 = --null halves
NO_EXT = --no-baseline-extension

# the physics checks -> validation/report.md, report.json (commit them); WORKERS=1 beside another job
WORKERS ?= 2
validate: setup
	$(PY) -m validation --workers $(WORKERS)

demo: setup
	$(PY) -m cutting.demo --out $(OUT)/demo

# the shipped synthetic example campaign: the effect library's cut and parameter set, each test's
# record joined from EXAMPLE_PACKINGS packings of its own (seeds 501 on: no model seed, no
# loop-check default); hidden: a 50 um edge radius (truth in the answer file only). 16 cuts: 42 min
# measured here two at a time beside one other YADE job.
EXAMPLE_PACKINGS ?= 4
SYNTH_CUT := --preset tiny --duration-ms 0.15 --params $(LIBRARY_PARAMS) --packings $(EXAMPLE_PACKINGS) --first-seed 501
example-campaign: setup
	$(PY) -m cutting synth --campaign cutting/campaigns/synthetic_tiny.csv $(SYNTH_CUT) \
	  --hidden edge_radius=50 --answer examples/synthetic_tiny.answer.json --out examples/synthetic_tiny

# the noise-aware loop on LOOPCHECK_CAMPAIGNS generated DEM campaigns per case (clean, above and
# below the library's detection limits): scores, campaign folders and answers kept in
# cutting/loopchecks/tiny/ (commit them: a re-run carries on where it stopped, and a re-score
# under a new library re-uses the campaigns). docs/loop.md
# LOOPCHECK_PACKINGS=K: records of K joined packings; the edge radius's design limit, where its
# "above" case starts, falls with K (12-seed library: K = 1 / 3 / 4: 54 / 21 / 18 um; K = 4 is
# the shipped example's design); K > 1 has its own folder, cutting/loopchecks/tiny_kK
LOOPCHECK_CAMPAIGNS ?= 10
LOOPCHECK_PACKINGS ?= 1
LOOPCHECK_OUT ?= cutting/loopchecks/tiny$(if $(filter-out 1,$(LOOPCHECK_PACKINGS)),_k$(LOOPCHECK_PACKINGS))
loop-check: setup
	$(PY) -m cutting.loopcheck $(BEFORE_T18) --library cutting/libraries/tiny --campaigns $(LOOPCHECK_CAMPAIGNS) \
	  --packings $(LOOPCHECK_PACKINGS) --out $(LOOPCHECK_OUT)

# the K = 1 loop-check made from the K = 3 check's records (cutting.split_check: each record's
# three packings are three K = 1 campaigns; no new measured cut, only the confirmation cuts on
# the model seeds, one seed each): cases clean, edge_radius=60 (above the K = 1 limit of 54 um),
# edge_radius=6.3 (below it)
SPLIT_ARGS = $(BEFORE_T18) --library cutting/libraries/tiny --packings 1 --split-from cutting/loopchecks/tiny_k3 \
  --campaigns 12 --cases clean edge_radius=60 edge_radius=6.3 --confirm-seeds 1 --out cutting/loopchecks/tiny_k1_split
loop-check-split: setup
	$(PY) -m cutting.loopcheck $(SPLIT_ARGS)

# the effect library of the tiny preset with its calibrated set (paired arms x feeds x model seeds
# 1001...; 2-3 min a cut on one core here, cached by spec hash, extended rather than re-cut): docs/loop.md
# The pilot with the shipped set (4 seeds) is kept in cutting/libraries/tiny_pilot.
# strength_scale=1.5: the strength direction dF/d ln s measured in DEM (without that arm the loop
# assumes F proportional to s; at tiny scale a stronger specimen is another fracture sequence).
# edge_radius=10 and wear_land=120 (session 13): the 20 um edge already gave most of the 60 um
# edge's signature, so the stretch below 20 um (where the "below" case and small-K limits
# fall) was an interpolation from zero; the 40 um wear land moved nothing beyond its scatter
# (no finite wear limit at any K), so a land three times as long tests whether wear can be seen.
LIBRARY_ARMS ?= baseline,edge_radius=10,edge_radius=20,edge_radius=60,wear_land=40,wear_land=120,strength_scale=1.5
LIBRARY_SEEDS ?= 12
effect-library: setup
	$(PY) -m cutting library --preset tiny --seeds $(LIBRARY_SEEDS) --arms $(LIBRARY_ARMS) --params $(LIBRARY_PARAMS) \
	  --out cutting/libraries/tiny

# the baseline arm alone on 24 model seeds, 1001-1024 (its first 12 rows are the tiny library's own):
# is the tiny library's 12-seed baseline a low draw?  Then the measured clean cuts of the K = 3
# loop-check against the new seeds 1013-1024 only (cuts.md; docs/loop.md section 5). 24 cuts.
baseline-library: setup
	$(PY) -m cutting library --preset tiny --seeds 24 --arms baseline --params $(LIBRARY_PARAMS) \
	  --out cutting/libraries/tiny_baseline
	$(PY) -m cutting.signature_check --library cutting/libraries/tiny_baseline --loopcheck cutting/loopchecks/tiny_k3 \
	  --cuts-only --model-seeds 1013-1024 --out cutting/libraries/tiny_baseline

# the 60 um edge arm on the baseline library's 24 model seeds, 1001-1024 (docs/preregistered.md
# test 3): is the low reading of a 60 um edge the 12-seed library's draw of that arm?  Its rows
# start from the baseline library's and the tiny library's 60 um rows (same spec hashes: kept),
# so 24 cuts are new; then the test's calls on both loop-checks with the 12 and the 24 seeds.
edge60-library: setup
	@test -f cutting/libraries/tiny_edge60/library.csv || (mkdir -p cutting/libraries/tiny_edge60 && \
	  (cat cutting/libraries/tiny_baseline/library.csv; grep '^edge_radius=60,' cutting/libraries/tiny/library.csv) \
	  > cutting/libraries/tiny_edge60/library.csv.tmp && mv cutting/libraries/tiny_edge60/library.csv.tmp \
	  cutting/libraries/tiny_edge60/library.csv)
	$(PY) -m cutting library --preset tiny --seeds 24 --arms baseline,edge_radius=60 --params $(LIBRARY_PARAMS) \
	  --out cutting/libraries/tiny_edge60
	$(PY) -m cutting.loopcheck $(SPLIT_ARGS) --campaigns-only
	for lc in tiny_k3 tiny_k1_split; do \
	  $(PY) -m cutting.covariance_check $(BEFORE_T18) --library cutting/libraries/tiny_edge60 --loopcheck cutting/loopchecks/$$lc \
	    --cases edge_radius_60 --model-seeds 1001-1012 --out cutting/libraries/tiny_edge60/$$lc-seeds12 && \
	  $(PY) -m cutting.covariance_check $(BEFORE_T18) --library cutting/libraries/tiny_edge60 --loopcheck cutting/loopchecks/$$lc \
	    --cases edge_radius_60 --out cutting/libraries/tiny_edge60/$$lc-seeds24 || exit 1; done

# the test on the asinh scale (cutting.scale; tests 4-8 of docs/preregistered.md): no DEM cut,
# the committed libraries and loop-check records only, a few minutes
SCALE_CHECK = $(PY) -m cutting.covariance_check --scale asinh
# every arm of the tiny library on 24 model seeds, 1001-1024 (docs/preregistered.md, after test 11:
# the candidates' arms on twice the seeds).  Its rows start from the tiny library's (1001-1012,
# every arm) and the 60 um edge library's (baseline and 60 um on 1013-1024; same spec hashes: kept);
# 120 new cuts, seed by seed, so a stopped build leaves whole seeds.  It extends where it stopped.
library24: setup
	@test -f cutting/libraries/tiny24/library.csv || (mkdir -p cutting/libraries/tiny24 && \
	  (cat cutting/libraries/tiny/library.csv; awk -F, 'NR > 1 && $$6 >= 1013' cutting/libraries/tiny_edge60/library.csv) \
	  > cutting/libraries/tiny24/library.csv.tmp && mv cutting/libraries/tiny24/library.csv.tmp \
	  cutting/libraries/tiny24/library.csv)
	$(PY) -m cutting library --preset tiny --seeds 24 --arms $(LIBRARY_ARMS) --params $(LIBRARY_PARAMS) \
	  --out cutting/libraries/tiny24

# test 12's reading (docs/preregistered.md): the test alone, every candidate, on the complete
# 24-seed library (make library24 first: it completes the build, so nothing is read from a
# partial library); a few minutes, no DEM cut
T24 = cutting/libraries/tiny24
library24-check: library24
	$(PY) -m cutting.loopcheck $(SPLIT_ARGS) --campaigns-only
	for sc in asinh linear; do \
	  $(PY) -m cutting.covariance_check $(BEFORE_T18) --library $(T24) $(NO_EXT) --loopcheck cutting/loopchecks/tiny_k1_split --scale $$sc \
	    --cases edge_radius_60 edge_radius_6.3 --out $(T24)/checks/tiny_k1_split-$$sc && \
	  $(PY) -m cutting.covariance_check $(BEFORE_T18) --library $(T24) $(NO_EXT) --loopcheck cutting/loopchecks/tiny_k1_fresh_asinh --scale $$sc \
	    --out $(T24)/checks/tiny_k1_fresh-$$sc || exit 1; done
	$(SCALE_CHECK) $(BEFORE_T18) --library $(T24) $(NO_EXT) --loopcheck cutting/loopchecks/tiny_k3 --record-packings 3 \
	  --out $(T24)/checks/tiny_k3-asinh-grouped3
	$(SCALE_CHECK) $(BEFORE_T18) --library $(T24) $(NO_EXT) --loopcheck cutting/loopchecks/tiny_k1_split --model-seeds 1013-1024 \
	  --cases edge_radius_60 edge_radius_6.3 --out $(T24)/checks/tiny_k1_split-asinh-seeds1013
	$(SCALE_CHECK) $(BEFORE_T18) --library $(T24) $(NO_EXT) --loopcheck cutting/loopchecks/tiny_k1_fresh_asinh --model-seeds 1013-1024 \
	  --out $(T24)/checks/tiny_k1_fresh-asinh-seeds1013

scale-check: setup
	$(PY) -m cutting.loopcheck $(SPLIT_ARGS) --campaigns-only
	$(SCALE_CHECK) $(BEFORE_T18) --library cutting/libraries/tiny_edge60 --loopcheck cutting/loopchecks/tiny_k1_split \
	  --cases edge_radius_60 edge_radius_6.3 --out cutting/libraries/tiny_edge60/tiny_k1_split-asinh
	$(SCALE_CHECK) $(BEFORE_T18) --library cutting/libraries/tiny_edge60 --loopcheck cutting/loopchecks/tiny_k3 \
	  --cases edge_radius_60 edge_radius_6.3 --out cutting/libraries/tiny_edge60/tiny_k3-asinh
	$(SCALE_CHECK) $(BEFORE_T18) --library cutting/libraries/tiny --loopcheck cutting/loopchecks/tiny_k1_split \
	  --cases edge_radius_60 edge_radius_6.3 --out cutting/libraries/tiny/checks/tiny_k1_split-asinh
	$(SCALE_CHECK) $(BEFORE_T18) --library cutting/libraries/tiny_edge60 --loopcheck cutting/loopchecks/tiny_k1_split \
	  --cases edge_radius_60 edge_radius_6.3 --model-seeds 1001-1012 \
	  --out cutting/libraries/tiny_edge60/tiny_k1_split-asinh-seeds12
	$(SCALE_CHECK) $(BEFORE_T18) --library cutting/libraries/tiny_edge60 --loopcheck cutting/loopchecks/tiny_k3 \
	  --record-packings 3 --out cutting/libraries/tiny_edge60/tiny_k3-asinh-grouped3
	$(PY) -m cutting.covariance_check $(BEFORE_T18) --library cutting/libraries/tiny --loopcheck cutting/loopchecks/tiny_k1_split \
	  --cases edge_radius_60 edge_radius_6.3 --out cutting/libraries/tiny/checks/tiny_k1_split-linear
	for sc in asinh linear; do $(PY) -m cutting.covariance_check $(BEFORE_T18) --library cutting/libraries/tiny \
	  --loopcheck cutting/loopchecks/tiny_k1_fresh_asinh --scale $$sc --out cutting/loopchecks/tiny_k1_fresh_asinh/check-$$sc \
	  || exit 1; done
	$(SCALE_CHECK) --library cutting/libraries/tiny --loopcheck cutting/loopchecks/tiny_k1_fresh_asinh --null records \
	  --out cutting/loopchecks/tiny_k1_fresh_asinh/check-asinh-records
	$(PY) -m cutting.loopcheck $(BEFORE_T18) --library cutting/libraries/tiny --packings 1 --split-from cutting/loopchecks/tiny_k3 \
	  --campaigns 12 --cases clean edge_radius=60 edge_radius=6.3 --confirm-seeds 0 --scale asinh \
	  --out cutting/loopchecks/tiny_k1_asinh_split

# the K = 1 split loop-check with the test on the asinh scale AND its DEM gate (one confirmation
# seed): the confirmation cuts are new (about 2-4 per campaign that passes the threshold)
loop-check-asinh: setup
	$(PY) -m cutting.loopcheck $(BEFORE_T18) --library cutting/libraries/tiny --packings 1 --split-from cutting/loopchecks/tiny_k3 \
	  --campaigns 12 --cases clean edge_radius=60 edge_radius=6.3 --confirm-seeds 1 --scale asinh \
	  --out cutting/loopchecks/tiny_k1_asinh_gate_split

# test 14 (docs/preregistered.md): the loop deciding on the linear scale and valuing on the asinh
# scale, with its DEM gate (one confirmation seed), on the K = 1 split campaigns' 60 um edge and
# on test 13's fresh clean campaigns (their cuts re-used where cached; new: the confirmation cuts)
HYBRID = $(BEFORE_T18) --library cutting/libraries/tiny --packings 1 --campaigns 12 --confirm-seeds 1 --estimate-scale asinh
loop-check-hybrid: setup
	$(PY) -m cutting.loopcheck $(HYBRID) --split-from cutting/loopchecks/tiny_k3 --cases edge_radius=60 \
	  --out cutting/loopchecks/tiny_k1_hybrid_split
	$(PY) -m cutting.loopcheck $(HYBRID) --cases clean --first-seed 601 --out cutting/loopchecks/tiny_k1_fresh_hybrid

# test 15 (docs/preregistered.md): test 14's loop and campaigns with three confirmation seeds
loop-check-hybrid3: setup
	$(PY) -m cutting.loopcheck $(subst --confirm-seeds 1,--confirm-seeds 3,$(HYBRID)) --split-from cutting/loopchecks/tiny_k3 \
	  --cases edge_radius=60 --out cutting/loopchecks/tiny_k1_hybrid3_split
	$(PY) -m cutting.loopcheck $(subst --confirm-seeds 1,--confirm-seeds 3,$(HYBRID)) --cases clean --first-seed 601 \
	  --out cutting/loopchecks/tiny_k1_fresh_hybrid3

# test 16 (docs/preregistered.md): the asinh scale under the shrunk rule on the 24-seed library,
# on new campaigns (clean: seeds 649-696; a hidden 60 um edge: 697-744).  Stage 1 cuts them and
# reads the test alone; stage 2 adds the three-seed DEM gate (campaigns re-used)
SHRUNK24 = $(BEFORE_T18) --library cutting/libraries/tiny24 --packings 1 --campaigns 12 --scale asinh --measured-covariance shrunk
S24_CLEAN = cutting/loopchecks/tiny24_k1_fresh_shrunk
S24_EDGE = cutting/loopchecks/tiny24_k1_edge60_shrunk
loop-check-shrunk24-test: setup
	$(PY) -m cutting.loopcheck $(SHRUNK24) $(NO_EXT) --confirm-seeds 0 --cases clean --first-seed 649 --out $(S24_CLEAN)
	$(PY) -m cutting.loopcheck $(SHRUNK24) $(NO_EXT) --confirm-seeds 0 --cases edge_radius=60 --first-seed 697 --out $(S24_EDGE)
	$(PY) -m cutting.covariance_check $(BEFORE_T18) --library cutting/libraries/tiny24 $(NO_EXT) --loopcheck $(S24_CLEAN) --scale asinh \
	  --out $(S24_CLEAN)/check-asinh
	$(PY) -m cutting.covariance_check $(BEFORE_T18) --library cutting/libraries/tiny24 $(NO_EXT) --loopcheck $(S24_EDGE) --scale asinh \
	  --cases edge_radius_60 --out $(S24_EDGE)/check-asinh
loop-check-shrunk24: setup
	$(PY) -m cutting.loopcheck $(SHRUNK24) $(NO_EXT) --confirm-seeds 3 --cases clean --first-seed 649 --out $(S24_CLEAN)
	$(PY) -m cutting.loopcheck $(SHRUNK24) $(NO_EXT) --confirm-seeds 3 --cases edge_radius=60 --first-seed 697 --out $(S24_EDGE)

# preregistered test 17 (docs/preregistered.md): tiny24's baseline arm on 48 more model seeds
# (1025-1072), both feeds; the rows the baseline check cut (h 0.06 mm, 1025-1036) are kept
baseline72-library: setup
	@test -f cutting/libraries/tiny_baseline72/library.csv || (mkdir -p cutting/libraries/tiny_baseline72 && \
	  awk -F, 'NR == 1 || $$6 >= 1025' cutting/libraries/tiny24/checks/baseline/new-baseline/library.csv \
	  > cutting/libraries/tiny_baseline72/library.csv.tmp && mv cutting/libraries/tiny_baseline72/library.csv.tmp \
	  cutting/libraries/tiny_baseline72/library.csv)
	$(PY) -m cutting library --preset tiny --seeds 48 --first-model-seed 1025 --arms baseline --params $(LIBRARY_PARAMS) \
	  --out cutting/libraries/tiny_baseline72

# preregistered tests 17 and 18's campaigns and readings (docs/preregistered.md; 18: the halves
# null drawn at random, with the extension and, beside, without it): 12 new clean K = 1
# campaigns on seeds 757-804 under the extended model, then the test alone on them and on test
# 16's edge campaigns (697-744), both scales; beside, not judged: the seen clean sets 601-648 and
# 649-696. The extension is used complete (make baseline72-library first; a part-built one is refused)
B72 = --baseline-extension cutting/libraries/tiny_baseline72
T17_CLEAN = cutting/loopchecks/tiny24_k1_fresh_b72
loop-check-b72-test: setup
	$(PY) -m cutting.loopcheck $(SHRUNK24) $(B72) --confirm-seeds 0 --cases clean --first-seed 757 --out $(T17_CLEAN)
	for sc in asinh linear; do \
	  $(PY) -m cutting.covariance_check $(BEFORE_T18) --library $(T24) $(B72) --loopcheck $(T17_CLEAN) --scale $$sc \
	    --out $(T17_CLEAN)/check-$$sc && \
	  $(PY) -m cutting.covariance_check $(BEFORE_T18) --library $(T24) $(B72) --loopcheck $(S24_EDGE) --scale $$sc \
	    --cases edge_radius_60 --out $(S24_EDGE)/check-$$sc-b72 && \
	  $(PY) -m cutting.covariance_check $(BEFORE_T18) --library $(T24) $(B72) --loopcheck $(S24_CLEAN) --scale $$sc \
	    --out $(S24_CLEAN)/check-$$sc-b72 && \
	  $(PY) -m cutting.covariance_check $(BEFORE_T18) --library $(T24) $(B72) --loopcheck cutting/loopchecks/tiny_k1_fresh_asinh \
	    --scale $$sc --out cutting/loopchecks/tiny_k1_fresh_asinh/check-$$sc-b72 || exit 1; done
	for sc in asinh linear; do for x in -b72 ""; do ext="$(NO_EXT)"; test -z "$$x" || ext="$(B72)"; \
	  $(PY) -m cutting.covariance_check --library $(T24) $$ext --null random_halves --loopcheck $(T17_CLEAN) \
	    --scale $$sc --out $(T17_CLEAN)/check-$$sc$$x-random && \
	  $(PY) -m cutting.covariance_check --library $(T24) $$ext --null random_halves --loopcheck $(S24_EDGE) \
	    --scale $$sc --cases edge_radius_60 --out $(S24_EDGE)/check-$$sc$$x-random && \
	  $(PY) -m cutting.covariance_check --library $(T24) $$ext --null random_halves --loopcheck $(S24_CLEAN) \
	    --scale $$sc --out $(S24_CLEAN)/check-$$sc$$x-random && \
	  $(PY) -m cutting.covariance_check --library $(T24) $$ext --null random_halves \
	    --loopcheck cutting/loopchecks/tiny_k1_fresh_asinh --scale $$sc \
	    --out cutting/loopchecks/tiny_k1_fresh_asinh/check-$$sc$$x-random || exit 1; done; done

# test 17's gated stage (docs/preregistered.md): the same campaigns (copied, re-used, not re-cut)
# with the three-seed DEM gate under the extended model
T17_GATED = $(SHRUNK24) $(B72) --confirm-seeds 3
loop-check-b72-gated: setup
	for d in tiny24_k1_fresh_b72:tiny24_k1_fresh_b72_gated tiny24_k1_edge60_shrunk:tiny24_k1_edge60_b72_gated; do \
	  src=cutting/loopchecks/$${d%%:*}; dst=cutting/loopchecks/$${d##*:}; mkdir -p $$dst; \
	  test -d $$dst/campaigns || cp -r $$src/campaigns $$src/answers $$dst/ || exit 1; done
	$(PY) -m cutting.loopcheck $(T17_GATED) --cases clean --first-seed 757 --out cutting/loopchecks/tiny24_k1_fresh_b72_gated
	$(PY) -m cutting.loopcheck $(T17_GATED) --cases edge_radius=60 --first-seed 697 \
	  --out cutting/loopchecks/tiny24_k1_edge60_b72_gated

# preregistered test 19 (docs/preregistered.md): a hidden 19 um edge (0.3 x tiny24's K = 1 design
# limit with the extension) on 12 new K = 1 campaigns (seeds 805-852), the test alone under the
# loop's present defaults (tiny24's named extension, the random halves), asinh scale, shrunk rule
T19 = --library cutting/libraries/tiny24 --packings 1 --campaigns 12 --scale asinh --measured-covariance shrunk
loop-check-below-test: setup
	$(PY) -m cutting.loopcheck $(T19) --confirm-seeds 0 --cases edge_radius=19 --first-seed 805 \
	  --out cutting/loopchecks/tiny24_k1_edge19_defaults

# the loop-check under the loop's defaults, one table (clean, edge above, edge below; the wear land
# cannot have an "above" case, its limit is infinite, and the table says so): tiny24 with its
# named 72-seed baseline, the random halves, the asinh scale, the shrunk rule and the three-seed
# DEM gate, on the committed K = 1 campaigns (copied, not re-cut): clean 757-804 (test 17),
# a 60 um edge 697-744 (test 16), a 19 um edge below its limit 805-852 (test 19, whose gated
# stage this is); each folder copied to a .tmp name first, so a stopped copy is redone
DEFAULTS_CHECK = cutting/loopchecks/tiny24_k1_defaults
loop-check-defaults: setup
	for d in tiny24_k1_fresh_b72:clean tiny24_k1_edge60_shrunk:edge_radius_60 tiny24_k1_edge19_defaults:edge_radius_19; do \
	  src=cutting/loopchecks/$${d%%:*}; tag=$${d##*:}; mkdir -p $(DEFAULTS_CHECK)/campaigns $(DEFAULTS_CHECK)/answers; \
	  for k in campaigns answers; do test -d $(DEFAULTS_CHECK)/$$k/$$tag || { rm -rf $(DEFAULTS_CHECK)/$$k/$$tag.tmp && \
	    cp -r $$src/$$k/$$tag $(DEFAULTS_CHECK)/$$k/$$tag.tmp && mv $(DEFAULTS_CHECK)/$$k/$$tag.tmp $(DEFAULTS_CHECK)/$$k/$$tag; } \
	    || exit 1; done; done
	$(PY) -m cutting.loopcheck $(T19) --confirm-seeds 3 --cases clean@757 edge_radius=60@697 edge_radius=19@805 \
	  --out $(DEFAULTS_CHECK)

# the wear library on the long tiny specimen (docs/preregistered.md, test 21, stage 1): one feed,
# five arms, 12 seeds (60 cuts, 8 of them test 20's; about 4.5 h of both cores), reusable across
# sessions: an interrupted build keeps every batch it cut
WEAR_LONG_ARMS = baseline,edge_radius=60,wear_land=120,wear_land=240,strength_scale=1.5
wear-long-library: setup
	$(PY) -m cutting library --preset tiny_long --feeds-mm 0.06 --seeds 12 --duration-ms 0.3 \
	  --arms $(WEAR_LONG_ARMS) --params $(LIBRARY_PARAMS) --out cutting/libraries/tiny_long

# test 21, stage 2: 10 K = 1 campaigns of the wear land at WEAR_LONG_V um per cut (1.25 x the
# library's K = 1 limit, stage 1's reading; required) under the loop's defaults, seeds from 1.
# Not run: stage 1 read the limit as infinite (docs/preregistered.md, test 21's result), which by
# the test's rule blocks the case; kept for a library with a finite limit.
WEAR_LONG_CHECK = cutting/loopchecks/tiny_long_k1_wear
loop-check-wear-long: setup
	@test -n "$(WEAR_LONG_V)" || { echo "loop-check-wear-long: set WEAR_LONG_V (um per cut, docs/preregistered.md test 21)" >&2; exit 2; }
	$(PY) -m cutting.loopcheck --library cutting/libraries/tiny_long --packings 1 --campaigns 10 --scale asinh \
	  --measured-covariance shrunk --confirm-seeds 3 --cases wear_land=$(WEAR_LONG_V) --first-seed 1 --out $(WEAR_LONG_CHECK)

# where the wear land's force comes from: the library's wear-land cells re-cut with the flank
# force recorded apart (cutting.flank_check; 24 cuts, about 70 min of one core)
flank-check: setup
	$(PY) -m cutting.flank_check --library cutting/libraries/tiny --arm wear_land=120 --feed-mm 0.06 \
	  --out cutting/libraries/tiny/checks/flank-wear_land120-h0.06

# test 20 (docs/preregistered.md): the same cells on a specimen twice as long, cut twice as long,
# on the four seeds where the land leaves Ft at the sharp tool's level (8 cuts, ~4 x a library cut)
flank-check-long: setup
	$(PY) -m cutting.flank_check --library cutting/libraries/tiny --arm wear_land=120 --feed-mm 0.06 \
	  --seeds 1007-1010 --length-mm 0.8 --duration-ms 0.3 --out cutting/libraries/tiny/checks/flank-wear_land120-h0.06-long0.8

pack: setup
	$(PY) -m slipcast pack --preset $(PRESET) --out $(OUT)/packing-$(PRESET)

calibration-tests: setup
	$(PY) -m calibration run --preset quick --out $(OUT)/calibration-quick

signature: setup
	$(PY) -m calibration signature --preset quick --out $(OUT)/signature-quick

ratecheck: setup
	$(PY) -m calibration ratecheck --preset quick --out $(OUT)/ratecheck-quick

cut: setup
	$(PY) -m cutting campaign --campaign cutting/campaigns/reference.csv --preset quick --out $(OUT)/cut-quick

bench: setup
	$(PY) -m cutting.bench --out bench --paper

sweep: setup
	$(PY) -m calibration sweep $(TABLE)

calibrate: setup
	$(PY) -m calibration fit --card calibration/materials/scfs.json --preset quick --save-params calibration/params/fitted.json --out $(OUT)/fit-quick

# the SCFS card fitted at the tiny preset (the demo's and the effect library's parameter set)
calibrate-tiny: setup
	$(PY) -m calibration fit --card calibration/materials/scfs.json --preset tiny --seeds 3 --max-evals 16 \
	  --params calibration/params/scfs_quick_fit.json --save-params calibration/params/scfs_tiny_fit.json --out $(OUT)/fit-tiny

clean:
	rm -rf $(OUT) .pytest_cache

# the time-step study (paired seeds; rest energy + cut ensemble; ~1 h on 2 cores)
timestep-study: setup
	$(PY) -m validation.timestep --out $(OUT)/timestep

# the reference study's paper-scale cut (~12 h here; its results are shipped in examples/paper_cut/):
# checkpoints every 20 000 steps, resumes from runs/ or from a checkpoint packed into
# examples/paper_cut/checkpoint/ by paper-cut-save; THREADS=2 for one cut alone
THREADS ?= 1
paper-cut: setup
	$(PY) -m cutting.paper_cut run --threads $(THREADS)

# pack the paper cut's latest checkpoint into examples/paper_cut/ (commit it to carry the run on)
paper-cut-save: setup
	$(PY) -m cutting.paper_cut save-checkpoint
