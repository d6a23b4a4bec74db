# The hdr3d pipeline over a capture folder (docs/pipeline.md):
#
#   capture (hdr3d-synth or hdr3d-capture, docs/capture-layout.md)
#     -> plan the groups          (hdr3d-groups: cameras and exposure groups, from the capture)
#     -> calibrate the rig        (hdr3d-calibrate, from a checkerboard capture; optional)
#     -> estimate the response    (hdr3d-estimate-response, from a Wyckoff capture; optional)
#     -> per exposure group and camera:
#          merge-depth            (hdr3d-merge-depth: HDR depth, paper eq. 8)
#          merge-image            (hdr3d-merge-image: HDR radiance)
#          back-project           (hdr3d-backproject: 7-D points, light from every camera)
#     -> per group: merge-cloud   (hdr3d-merge-cloud: one cloud, eq. 10-11)
#                   render        (hdr3d-render: the view of a virtual camera)
#
# Every capture setup runs through the same rules: one camera x M exposures, N cameras x one
# exposure (ND filter or gain), N x M. A group is one cycle of the exposure sequence: frames
# gS .. gS+S-1 of every camera, with S = G when given, else the recorded sequence's length
# (recording.yaml) or the period of the frames' recorded exposures (hdr3d-groups). A group
# missing a frame or a camera (a dropped frame) is processed with the frames present and counted
# in one warning line. Every output depends only on its inputs, so `make -j2` processes groups
# and cameras in parallel and re-runs only what changed: a changed file, and a changed parameter
# (RIG, RESPONSE, DEPTH_MODEL, VIEW, G or a stage's *_OPTS, recorded in OUT/.params/).
#
#   make -f examples/Makefile CAPTURE=out/capture TOOLS=build/tools [G=frames-per-group] \
#        [OUT=CAPTURE/pipeline] [RESPONSE=response.yaml | WYCKOFF=wyckoff-capture] \
#        [RIG=rig.yaml | CALIBRATION=checkerboard-capture BOARD=11x8 SQUARE_M=0.035] \
#        [DEPTH_MODEL=CAPTURE/depth-model.yaml] [VIEW=examples/virtual-camera-eye.yaml] \
#        [MERGE_DEPTH_OPTS=...] [MERGE_IMAGE_OPTS=...] [BACKPROJECT_OPTS=...] \
#        [MERGE_CLOUD_OPTS=...] [RENDER_OPTS=...]
#
# Defaults: the capture's own rig.yaml and depth-model.yaml, its gt/response.yaml when it is
# synthetic (give RESPONSE or WYCKOFF for real data), and the shipped point-of-eye virtual camera.

CAPTURE ?= $(error give CAPTURE=capture-folder)
TOOLS ?= build/tools
G ?= 0
OUT ?= $(CAPTURE)/pipeline
HERE := $(dir $(lastword $(MAKEFILE_LIST)))
VIEW ?= $(HERE)virtual-camera-eye.yaml
BOARD ?= 11x8
SQUARE_M ?= 0.035
DEPTH_MODEL ?= $(CAPTURE)/depth-model.yaml
BATCH ?= 1
THREADS ?= 1
INTERMEDIATE_EXR ?= none

# The plan (OUT/groups.mk): cameras, groups and each group's frames, read from the capture by
# hdr3d-groups on every run. A wrong or empty capture stops here with the tool's one-line error.
PLAN := $(OUT)/groups.mk
PLAN_MESSAGES := $(shell '$(TOOLS)/hdr3d-groups' --capture '$(CAPTURE)' --group-size '$(G)' \
  -o '$(PLAN)' 2>&1)
ifneq ($(.SHELLSTATUS),0)
$(error $(or $(PLAN_MESSAGES),$(TOOLS)/hdr3d-groups failed))
endif
ifneq ($(PLAN_MESSAGES),)
$(warning $(PLAN_MESSAGES))
endif
include $(PLAN)
CAMERAS := $(HDR3D_CAMERAS)
GROUPS := $(HDR3D_GROUPS)

ifdef CALIBRATION
RIG := $(OUT)/calibrated-rig.yaml
else
RIG ?= $(CAPTURE)/rig.yaml
$(if $(wildcard $(RIG)),,$(error RIG=$(RIG): no such file))
endif
ifdef WYCKOFF
RESPONSE := $(OUT)/response.yaml
else
RESPONSE ?= $(CAPTURE)/gt/response.yaml
# srgb, rec709, linear: the tools' built-in 8-bit responses, no file.
$(if $(filter srgb rec709 linear,$(RESPONSE))$(wildcard $(RESPONSE)),,$(error \
  RESPONSE=$(RESPONSE): no such file (a real capture has no gt/: give RESPONSE=response.yaml, \
  RESPONSE=srgb or WYCKOFF=wyckoff-capture)))
endif
RESPONSE_FILE := $(filter-out srgb rec709 linear,$(RESPONSE))
$(if $(wildcard $(DEPTH_MODEL)),,$(error DEPTH_MODEL=$(DEPTH_MODEL): no such file))

# What each stage's outputs depend on besides their input files, one file per stage in
# OUT/.params/, rewritten (here, while make reads this file) only when its text changes, so a
# changed path or option re-runs that stage and everything after it. A dry run (make -n) writes
# nothing: a changed stamp is only shown as out of date.
PARAMS := $(OUT)/.params
.DEFAULT_GOAL := all
DRY_RUN := $(findstring n,$(firstword -$(MAKEFLAGS)))
stamp = $(if $(DRY_RUN),\
  $(if $(shell printf '%s\n' $(2) | cmp -s - '$(PARAMS)/$(1)' 2>/dev/null || echo changed),\
    $(eval $(PARAMS)/$(1): FORCE ; @:)),\
  $(shell mkdir -p '$(PARAMS)' && printf '%s\n' $(2) > '$(PARAMS)/$(1).new' && \
    { cmp -s '$(PARAMS)/$(1).new' '$(PARAMS)/$(1)' && rm '$(PARAMS)/$(1).new' || \
      mv '$(PARAMS)/$(1).new' '$(PARAMS)/$(1)'; }))
$(call stamp,merge-depth,'$(DEPTH_MODEL)' '$(HDR3D_GROUP_SIZE)' '$(INTERMEDIATE_EXR)' '$(MERGE_DEPTH_OPTS)')
$(call stamp,merge-image,'$(RESPONSE)' '$(HDR3D_GROUP_SIZE)' '$(INTERMEDIATE_EXR)' '$(MERGE_IMAGE_OPTS)')
$(call stamp,backproject,'$(RIG)' '$(BACKPROJECT_OPTS)')
$(call stamp,merge-cloud,'$(RIG)' '$(DEPTH_MODEL)' '$(MERGE_CLOUD_OPTS)')
$(call stamp,render,'$(RIG)' '$(VIEW)' '$(RENDER_OPTS)')

# Capture files of group $(1) (g000003), camera $(2): FRAMES, DEPTH or COLOUR ($(3)).
capture_files = $(addprefix $(CAPTURE)/,$($(1)_$(2)_$(3)))

VIEWS := $(foreach g,$(GROUPS),$(OUT)/$(g)/view.png)
CLOUDS := $(foreach g,$(GROUPS),$(OUT)/$(g)/merged.ply)

# How a stage's job runs. BATCH=1 (the default): make decides, file by file as always, which
# outputs are out of date, but each job is queued (in OUT/.queue/<tool>.jobs; its old output is
# removed, so that everything after it is redone too) and the queues are run at the end, stage by
# stage, by `hdr3d-<tool> --batch`: one process per stage and part instead of one per job, with
# byte-identical outputs. The queue of each stage is split into PARTS parts (default 2; GNU make
# 4.3 does not tell a makefile its -j, so give PARTS=N with -jN for N > 2) that make runs in
# parallel. BATCH=0: each job is its own process, run by its rule. A dry run (make -n) lists
# the jobs either way.
PARTS ?= 2
$(if $(filter-out 0,$(PARTS)),,$(error PARTS=$(PARTS): give 1 or more processes per stage))
QUEUE := $(OUT)/.queue
ifeq ($(BATCH)$(DRY_RUN),1)
# The job is appended by make itself ($(file), no shell) and the old output removed by one exec.
run = $(file >>$(QUEUE)/$(1).jobs,$(TOOLS)/hdr3d-$(1) $(strip $(2)))rm -f $@
$(shell rm -rf '$(QUEUE)' && mkdir -p '$(QUEUE)')
else ifeq ($(BATCH),1)
run = @rm -f $@ && printf '%s\n' '$(TOOLS)/hdr3d-$(1) $(strip $(2))' >> $(QUEUE)/$(1).jobs
else
run = $(TOOLS)/hdr3d-$(1) $(2)
endif
# Every group's folder, made once here rather than by one process per rule.
ifeq ($(DRY_RUN),)
$(shell mkdir -p $(addprefix '$(OUT)'/,$(GROUPS)))
endif

.PHONY: all clouds clean FORCE
.DELETE_ON_ERROR:
.SECONDARY:  # keep every stage's output: they are results, not temporaries
.SECONDEXPANSION:

ifeq ($(BATCH)$(DRY_RUN),1)
# flush-<tool>-<part>: part <part> of the tool's queue (its jobs part, part + PARTS, ...) in one
# process, after the stages it reads from.
PART_LIST := $(shell seq 0 $$(($(PARTS) - 1)))
flush_after = $(foreach t,$(1),$(foreach p,$(PART_LIST),flush-$(t)-$(p)))
define flush_rule
flush-$(1)-$(2): $(3)
	@[ ! -s $(QUEUE)/$(1).jobs ] || awk 'NR % $(PARTS) == $(2)' $(QUEUE)/$(1).jobs \
	  | sed 's/^[^ ]* //' | $(TOOLS)/hdr3d-$(1) --batch -
.PHONY: flush-$(1)-$(2)
endef
# What the goal needs queued first: every view, or with `make clouds` every merged cloud.
QUEUED := $(if $(filter clouds,$(MAKECMDGOALS)),$(CLOUDS),$(VIEWS))
$(foreach p,$(PART_LIST),$(eval $(call flush_rule,merge-depth,$(p),$(QUEUED))))
$(foreach p,$(PART_LIST),$(eval $(call flush_rule,merge-image,$(p),$(QUEUED))))
$(foreach p,$(PART_LIST),$(eval $(call flush_rule,backproject,$(p),\
  $(call flush_after,merge-depth merge-image))))
$(foreach p,$(PART_LIST),$(eval $(call flush_rule,merge-cloud,$(p),$(call flush_after,backproject))))
$(foreach p,$(PART_LIST),$(eval $(call flush_rule,render,$(p),$(call flush_after,merge-cloud))))
all: $(call flush_after,render)
clouds: $(call flush_after,merge-cloud)
else
all: $(VIEWS)
clouds: $(CLOUDS)
endif
all:
	@echo "pipeline outputs in $(OUT): $(words $(GROUPS)) group(s) x $(words $(CAMERAS)) camera(s)"

$(OUT)/calibrated-rig.yaml: $(wildcard $(CALIBRATION)/*/*.yaml)
	@mkdir -p $(@D)
	$(TOOLS)/hdr3d-calibrate --capture $(CALIBRATION) --board $(BOARD) --square-m $(SQUARE_M) \
	  -o $@ --report $(OUT)/calibration.json

$(OUT)/response.yaml: $(wildcard $(WYCKOFF)/$(firstword $(CAMERAS))/*.yaml)
	@mkdir -p $(@D)
	$(TOOLS)/hdr3d-estimate-response --capture $(WYCKOFF) --camera $(firstword $(CAMERAS)) -o $@ \
	  --report $(OUT)/response.json

# HDR depth of one camera in one group (paper eq. 8); one frame is passed through.
$(OUT)/%.depth.exr: $$(call capture_files,$$(*D),$$(*F),DEPTH) $(DEPTH_MODEL) $(PARAMS)/merge-depth
	$(call run,merge-depth,--threads $(THREADS) $(call capture_files,$(*D),$(*F),DEPTH) \
	  --depth-model $(DEPTH_MODEL) --exr-compression $(INTERMEDIATE_EXR) $(MERGE_DEPTH_OPTS) -o $@)

# HDR radiance of one camera's colour sensor in one group.
$(OUT)/%.radiance.exr: $$(call capture_files,$$(*D),$$(*F),FRAMES) \
                       $$(call capture_files,$$(*D),$$(*F),COLOUR) $(RESPONSE_FILE) $(PARAMS)/merge-image
	$(call run,merge-image,--threads $(THREADS) --frame $(call capture_files,$(*D),$(*F),FRAMES) \
	  --response $(RESPONSE) --exr-compression $(INTERMEDIATE_EXR) $(MERGE_IMAGE_OPTS) -o $@)

# 7-D points of one camera, with light from the HDR radiance of every camera of the group
# (eq. 4, 5, 9).
$(OUT)/%.ply: $(OUT)/%.depth.exr $$(foreach c,$$($$(*D)_CAMERAS),$(OUT)/$$(*D)/$$(c).radiance.exr) \
              $(RIG) $(PARAMS)/backproject
	$(call run,backproject,--threads $(THREADS) --rig $(RIG) --camera $(*F) --depth $< \
	  $(foreach c,$($(*D)_CAMERAS),--radiance $(c)=$(OUT)/$(*D)/$(c).radiance.exr) \
	  $(BACKPROJECT_OPTS) -o $@)

# One cloud per group (the order-free fusion; the rig gives each point's sensor origin); one
# camera's cloud is written unchanged.
$(OUT)/%/merged.ply: $$(foreach c,$$($$*_CAMERAS),$(OUT)/$$*/$$(c).ply) $(DEPTH_MODEL) $(RIG) \
                     $(PARAMS)/merge-cloud
	$(call run,merge-cloud,--threads $(THREADS) $(foreach c,$($*_CAMERAS),$(OUT)/$*/$(c).ply) \
	  --depth-model $(DEPTH_MODEL) --rig $(RIG) $(MERGE_CLOUD_OPTS) -o $@ \
	  --report $(@D)/merge-cloud.json)

# The view of the virtual camera: tonemapped PNG, radiance EXR, depth EXR and coverage.
$(OUT)/%/view.png: $(OUT)/%/merged.ply $(VIEW) $(RIG) $(PARAMS)/render
	$(call run,render,--threads $(THREADS) --cloud $< --view $(VIEW) --rig $(RIG) $(RENDER_OPTS) \
	  --png $@ --out-radiance $(@D)/view.exr --out-depth $(@D)/view-depth.exr \
	  --coverage $(@D)/view-coverage.png --report $(@D)/render.json)

clean:
	rm -rf $(OUT)

FORCE:
