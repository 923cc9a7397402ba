# rfr as a Crazyflie out-of-tree app (controller + estimator).
#
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware        # build cf2.bin
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware cload  # flash over the radio
#
# CRAZYFLIE_BASE is the user's checkout of bitcraze/crazyflie-firmware (with its
# submodules). The Rust staticlib is built by the Kbuild rule (cargo, thumbv7em-none-eabihf).
ifeq ($(strip $(CRAZYFLIE_BASE)),)
$(error set CRAZYFLIE_BASE to your crazyflie-firmware checkout, e.g. make CRAZYFLIE_BASE=$$HOME/crazyflie-firmware)
endif

OOT ?= $(CURDIR)
OOT_CONFIG := $(OOT)/app-config
# The firmware crate (this folder's parent); the Kbuild rule builds it with cargo.
# Overridable for a copy of this folder outside the repository (firmware/fw-check).
RFR_CRATE ?= $(abspath $(OOT)/..)
export RFR_CRATE
# The generated C header of the Rust ABI.
EXTRA_CFLAGS += -I$(RFR_CRATE)/include

include $(CRAZYFLIE_BASE)/tools/make/oot.mk
