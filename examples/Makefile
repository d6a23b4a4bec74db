# The hdr3d pipeline over a capture folder (docs/pipeline.md):
#
#   capture (hdr3d-synth or hdr3d-capture, docs/capture-layout.md)
#     -> calibrate the rig        (hdr3d-calibrate, from a checkerboard capture; optional)
#     -> estimate the response    (hdr3d-estimate-response, from a Wyckoff capture; optional)
#     -> per exposure group and camera:
#          merge-depth            (hdr3d-merge-depth: HDR depth, paper eq. 8)
#          merge-image            (hdr3d-merge-image: HDR radiance)
#          back-project           (hdr3d-backproject: 7-D points, light from every camera)
#     -> per group: merge-cloud   (hdr3d-merge-cloud: one cloud, eq. 10-11)
#                   render        (hdr3d-render: the view of a virtual camera)
#
# A group is G consecutive frames of every camera (G = the number of exposures in the cycle):
# frames gG .. gG+G-1 form group g. Every output depends only on its inputs, so `make -j2`
# processes groups and cameras in parallel and re-runs only what changed.
#
#   make -f examples/Makefile CAPTURE=out/capture TOOLS=build/tools G=2 \
#        [OUT=CAPTURE/pipeline] [RESPONSE=response.yaml | WYCKOFF=wyckoff-capture] \
#        [RIG=rig.yaml | CALIBRATION=checkerboard-capture BOARD=11x8 SQUARE_M=0.035] \
#        [VIEW=examples/virtual-camera-eye.yaml]
#
# Defaults: the capture's own rig.yaml, the capture's gt/response.yaml when it is synthetic
# (give RESPONSE or WYCKOFF for real data), and the shipped point-of-eye virtual camera.

CAPTURE ?= $(error give CAPTURE=capture-folder)
TOOLS ?= build/tools
G ?= 2
OUT ?= $(CAPTURE)/pipeline
HERE := $(dir $(lastword $(MAKEFILE_LIST)))
VIEW ?= $(HERE)virtual-camera-eye.yaml
BOARD ?= 11x8
SQUARE_M ?= 0.035

CAMERAS := $(notdir $(patsubst %/,%,$(dir $(wildcard $(CAPTURE)/*/000000.yaml))))
CAMERAS := $(filter-out gt pipeline,$(CAMERAS))
FIRST := $(firstword $(CAMERAS))
NFRAMES := $(words $(wildcard $(CAPTURE)/$(FIRST)/[0-9][0-9][0-9][0-9][0-9][0-9].yaml))
NGROUPS := $(shell echo $$(( $(NFRAMES) / $(G) )))
GROUPS := $(shell n=0; while [ $$n -lt $(NGROUPS) ]; do printf 'g%06d ' $$n; n=$$((n+1)); done)

ifdef CALIBRATION
RIG := $(OUT)/calibrated-rig.yaml
else
RIG ?= $(CAPTURE)/rig.yaml
endif
ifdef WYCKOFF
RESPONSE := $(OUT)/response.yaml
else
RESPONSE ?= $(CAPTURE)/gt/response.yaml
endif
DEPTH_MODEL := $(CAPTURE)/depth-model.yaml

# Frame YAML files of group $(1) (g000003) of camera $(2).
frame_number = $(shell expr $(patsubst g%,%,$(1)) \* $(G) + $(2))
group_frames = $(foreach i,$(shell n=0; while [ $$n -lt $(G) ]; do echo $$n; n=$$((n+1)); done),\
  $(CAPTURE)/$(2)/$(shell printf %06d $(call frame_number,$(1),$(i))).yaml)
depth_files = $(patsubst %.yaml,%.depth.png,$(call group_frames,$(1),$(2)))
colour_files = $(patsubst %.yaml,%.colour.png,$(call group_frames,$(1),$(2)))

VIEWS := $(foreach g,$(GROUPS),$(OUT)/$(g)/view.png)

.PHONY: all clouds clean
.DELETE_ON_ERROR:
.SECONDARY:  # keep every stage's output: they are results, not temporaries
.SECONDEXPANSION:

all: $(VIEWS)
	@echo "pipeline outputs in $(OUT): $(words $(GROUPS)) group(s) x $(words $(CAMERAS)) camera(s)"

clouds: $(foreach g,$(GROUPS),$(OUT)/$(g)/merged.ply)

$(OUT)/calibrated-rig.yaml: $(wildcard $(CALIBRATION)/*/*.yaml)
	@mkdir -p $(@D)
	$(TOOLS)/hdr3d-calibrate --capture $(CALIBRATION) --board $(BOARD) --square-m $(SQUARE_M) \
	  -o $@ --report $(OUT)/calibration.json

$(OUT)/response.yaml: $(wildcard $(WYCKOFF)/$(FIRST)/*.yaml)
	@mkdir -p $(@D)
	$(TOOLS)/hdr3d-estimate-response --capture $(WYCKOFF) --camera $(FIRST) -o $@ \
	  --report $(OUT)/response.json

# HDR depth of one camera in one group (paper eq. 8).
$(OUT)/%.depth.exr: $$(call depth_files,$$(*D),$$(*F)) $(DEPTH_MODEL)
	@mkdir -p $(@D)
	$(TOOLS)/hdr3d-merge-depth $(call depth_files,$(*D),$(*F)) --depth-model $(DEPTH_MODEL) -o $@

# HDR radiance of one camera's colour sensor in one group.
$(OUT)/%.radiance.exr: $$(call group_frames,$$(*D),$$(*F)) $$(call colour_files,$$(*D),$$(*F)) $(RESPONSE)
	@mkdir -p $(@D)
	$(TOOLS)/hdr3d-merge-image --frame $(call group_frames,$(*D),$(*F)) --response $(RESPONSE) -o $@

# 7-D points of one camera, with light from every camera's HDR radiance (eq. 4, 5, 9).
$(OUT)/%.ply: $(OUT)/%.depth.exr $$(foreach c,$(CAMERAS),$(OUT)/$$(*D)/$$(c).radiance.exr) $(RIG)
	$(TOOLS)/hdr3d-backproject --rig $(RIG) --camera $(*F) --depth $< \
	  $(foreach c,$(CAMERAS),--radiance $(c)=$(OUT)/$(*D)/$(c).radiance.exr) -o $@

# One cloud per group (the order-free fusion; the rig gives each point's sensor origin).
$(OUT)/%/merged.ply: $$(foreach c,$(CAMERAS),$(OUT)/$$*/$$(c).ply) $(DEPTH_MODEL) $(RIG)
	$(TOOLS)/hdr3d-merge-cloud $(foreach c,$(CAMERAS),$(OUT)/$*/$(c).ply) \
	  --depth-model $(DEPTH_MODEL) --rig $(RIG) -o $@ --report $(@D)/merge-cloud.json

# The view of the virtual camera: tonemapped PNG, radiance EXR, depth EXR and coverage.
$(OUT)/%/view.png: $(OUT)/%/merged.ply $(VIEW) $(RIG)
	$(TOOLS)/hdr3d-render --cloud $< --view $(VIEW) --rig $(RIG) --png $@ \
	  --out-radiance $(@D)/view.exr --out-depth $(@D)/view-depth.exr --coverage $(@D)/view-coverage.png --report $(@D)/render.json

clean:
	rm -rf $(OUT)
