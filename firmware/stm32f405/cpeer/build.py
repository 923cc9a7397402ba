#!/usr/bin/env python3
"""Builds the Crazyflie firmware's own C into a static library for the benchmark firmware.

    python3 firmware/stm32f405/cpeer/build.py <snapshot .tar.xz> <out dir>

Unpacks the firmware snapshot into <out dir>/src (never into the repository), writes
its cf2 configuration (`make cf2_defconfig`, then autoconf.h from the resulting .config,
as Kconfig does), and compiles with the firmware's own flags (its Makefile: -Os,
-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16, -fno-math-errno, its
defines and include paths):

- controller_lee.c, power_distribution_quadrotor.c (and num.c, which the latter calls);
- sensfusion6.c twice: Mahony (the cf2 default) and Madgwick
  (CONFIG_IMU_MADGWICK_QUATERNION), the Madgwick object's symbols renamed with `mw_`;
- kalman_core.c, mm_flow.c, mm_tof.c, mm_position.c, mm_pose.c, and the CMSIS-DSP
  functions they call (matrix multiply, transpose, scale; table sine and cosine);
- shim.c (this folder: loads the inputs into the firmware's structs outside the measured
  calls) against stubs/ (param.h, log.h, debug.h: the declaration macros expand to
  nothing), which shadow the firmware's headers.

The CCM-RAM section `.ccmbss` of the kernel's scratch matrices is renamed into `.bss`
(QEMU's STM32F405 has no CCM). Writes <out dir>/librfrcpeer.a and <out dir>/cpeer.txt
(compiler, flags, snapshot) for the report. The library is one relocatable object that
also holds the newlib libm and libgcc code the firmware links, with only the entry
points global (see the end of main).
"""
import os
import re
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
# The firmware's Makefile: ARCH_CFLAGS (release: -Os), without -g3 and -Werror.
CFLAGS = ["-Os", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16",
          "-fno-math-errno", "-DARM_MATH_CM4", "-D__FPU_PRESENT=1", "-mfp16-format=ieee",
          "-DSTM32F4XX", "-DSTM32F40_41xxx", "-DHSE_VALUE=8000000", "-DUSE_STDPERIPH_DRIVER",
          # tools/kbuild/Makefile.kbuild (KBUILD_CPPFLAGS, KBUILD_CFLAGS and its options)
          "-D__firmware__", "-fno-exceptions", "-fno-strict-aliasing", "-ffunction-sections",
          "-fdata-sections", "-std=gnu11", "-DCRAZYFLIE_FW", "-fno-delete-null-pointer-checks",
          "-fomit-frame-pointer", "-Wdouble-promotion"]
# The firmware Makefile's INCLUDES, in its order.
INCLUDES = ["vendor/CMSIS/CMSIS/Core/Include", "vendor/CMSIS/CMSIS/DSP/Include",
            "vendor/libdw1000/inc", "vendor/FreeRTOS/include",
            "vendor/FreeRTOS/portable/GCC/ARM_CM4F", "src/config", "src/platform/interface",
            "src/deck/interface", "src/deck/drivers/interface", "src/drivers/interface",
            "src/drivers/bosch/interface", "src/drivers/esp32/interface", "src/hal/interface",
            "src/modules/interface", "src/modules/interface/kalman_core",
            "src/modules/interface/lighthouse", "src/modules/interface/outlierfilter",
            "src/modules/interface/cpx", "src/modules/interface/p2pDTR",
            "src/modules/interface/controller", "src/modules/interface/estimator",
            "src/utils/interface", "src/utils/interface/kve", "src/utils/interface/lighthouse",
            "src/utils/interface/tdoa", "src/lib/CMSIS/STM32F4xx/Include",
            "src/lib/STM32F4xx_StdPeriph_Driver/inc"]
SOURCES = ["src/modules/src/controller/controller_lee.c",
           "src/modules/src/power_distribution_quadrotor.c",
           "src/utils/src/num.c",
           "src/modules/src/kalman_core/kalman_core.c",
           "src/modules/src/kalman_core/mm_flow.c",
           "src/modules/src/kalman_core/mm_tof.c",
           "src/modules/src/kalman_core/mm_position.c",
           "src/modules/src/kalman_core/mm_pose.c",
           "vendor/CMSIS/CMSIS/DSP/Source/MatrixFunctions/arm_mat_mult_f32.c",
           "vendor/CMSIS/CMSIS/DSP/Source/MatrixFunctions/arm_mat_trans_f32.c",
           "vendor/CMSIS/CMSIS/DSP/Source/MatrixFunctions/arm_mat_scale_f32.c",
           "vendor/CMSIS/CMSIS/DSP/Source/FastMathFunctions/arm_sin_f32.c",
           "vendor/CMSIS/CMSIS/DSP/Source/FastMathFunctions/arm_cos_f32.c",
           "vendor/CMSIS/CMSIS/DSP/Source/CommonTables/arm_common_tables.c"]
SENSFUSION = "src/modules/src/sensfusion6.c"


def autoconf(config: str, out: str) -> None:
    """autoconf.h from a Kconfig .config, as Kconfig writes it."""
    lines = ["/* Written by build.py from the snapshot's cf2_defconfig .config. */"]
    for line in open(config):
        m = re.match(r"^(CONFIG_\w+)=(.*)$", line.strip())
        if not m:
            continue
        k, v = m.groups()
        if v == "y":
            lines.append(f"#define {k} 1")
        elif v == "m":
            lines.append(f"#define {k}_MODULE 1")
        else:
            lines.append(f"#define {k} {v}")
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")


def run(cmd, **kw):
    subprocess.run(cmd, check=True, **kw)


def main() -> int:
    tarball, out = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    src = os.path.join(out, "src")
    if os.path.exists(src):
        shutil.rmtree(src)
    os.makedirs(src)
    run(["tar", "-xJf", tarball, "-C", src])
    fw = os.path.join(src, "crazyflie-firmware")
    run(["make", "-s", "-C", fw, "cf2_defconfig"], stdout=subprocess.DEVNULL)
    gen = os.path.join(out, "generated")
    os.makedirs(gen, exist_ok=True)
    autoconf(os.path.join(fw, "build", ".config"), os.path.join(gen, "autoconf.h"))
    inc = ["-I" + os.path.join(HERE, "stubs")] + ["-I" + os.path.join(fw, i) for i in INCLUDES] + ["-I" + gen]
    objs = []

    def cc(c, o, extra=()):
        run(["arm-none-eabi-gcc", *CFLAGS, *extra, *inc, "-c", c, "-o", o])
        objs.append(o)

    for s in SOURCES:
        cc(os.path.join(fw, s), os.path.join(out, os.path.basename(s)[:-2] + ".o"))
    cc(os.path.join(fw, SENSFUSION), os.path.join(out, "sensfusion6_mahony.o"))
    mw = os.path.join(out, "sensfusion6_madgwick.o")
    cc(os.path.join(fw, SENSFUSION), mw, ["-DCONFIG_IMU_MADGWICK_QUATERNION=1", "-UCONFIG_IMU_MAHONY_QUATERNION"])
    nm = subprocess.run(["arm-none-eabi-nm", "-g", "--defined-only", mw], check=True,
                        capture_output=True, text=True).stdout
    syms = os.path.join(out, "madgwick.syms")
    with open(syms, "w") as f:
        for line in nm.splitlines():
            name = line.split()[-1]
            f.write(f"{name} mw_{name}\n")
    run(["arm-none-eabi-objcopy", f"--redefine-syms={syms}", mw])
    cc(os.path.join(HERE, "shim.c"), os.path.join(out, "shim.o"))
    for o in objs:
        run(["arm-none-eabi-objcopy", "--rename-section", ".ccmbss=.bss.rfr_cpeer_ccmbss", o])
    # One relocatable object with the C library code the firmware links (newlib's libm:
    # single-precision sinf, cosf, atan2f …; libgcc's soft double helpers), all of its
    # symbols local but the entry points, so that the Rust code keeps compiler_builtins'
    # versions and its counts do not move. memcpy/memset stay undefined (compiler_builtins).
    arch = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
    libm = subprocess.run(["arm-none-eabi-gcc", *arch, "-print-file-name=libm.a"], check=True,
                          capture_output=True, text=True).stdout.strip()
    libgcc = subprocess.run(["arm-none-eabi-gcc", *arch, "-print-libgcc-file-name"], check=True,
                            capture_output=True, text=True).stdout.strip()
    whole = os.path.join(out, "cpeer_all.o")
    run(["arm-none-eabi-ld", "-r", "-o", whole, *objs, libm, libgcc])
    keep = os.path.join(out, "keep.syms")
    nm = subprocess.run(["arm-none-eabi-nm", "-g", "--defined-only", whole], check=True,
                        capture_output=True, text=True).stdout
    with open(keep, "w") as f:
        for line in nm.splitlines():
            name = line.split()[-1]
            if name.startswith(("rfr_c_", "sensfusion6", "mw_sensfusion6")):
                f.write(name + "\n")
    run(["arm-none-eabi-objcopy", f"--keep-global-symbols={keep}", whole])
    lib = os.path.join(out, "librfrcpeer.a")
    if os.path.exists(lib):
        os.remove(lib)
    run(["arm-none-eabi-ar", "rcs", lib, whole])
    ver = subprocess.run(["arm-none-eabi-gcc", "--version"], check=True, capture_output=True,
                         text=True).stdout.splitlines()[0]
    with open(os.path.join(out, "cpeer.txt"), "w") as f:
        f.write(f"{os.path.basename(tarball)}, {ver}, {' '.join(CFLAGS)}; newlib libm, libgcc\n")
    print(f"cpeer: {lib}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
