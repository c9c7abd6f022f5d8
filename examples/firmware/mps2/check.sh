#!/usr/bin/env bash
# check.sh: the firmware example on a Cortex-M4F and a Cortex-M7 in QEMU, against the host build.
#
# For each part it builds the flexarm-rt-ffi staticlib for thumbv7em-none-eabihf (Debian's rustc,
# which has the ARM backend, building `core` from rust-web-src: -Zbuild-std=core), links
# firmware.c with startup.c and mps2.ld by arm-none-eabi-gcc -Wall -Wextra -Werror, runs it on
# QEMU's MPS2 board for that core, and compares every CSV line with the same program built for
# the host: byte for byte (the %.17g text, so every double bit for bit; the f32 build against the
# host's f32 build, equally byte for byte). Then it prints, per part
# and scenario, the instructions per tick and the stack of init and step (mps2.h), and flash and
# RAM of the linked image by component (from the linker map).
#
# Usage (from the repository root): examples/firmware/mps2/check.sh [OUT_DIR]
#   PARTS="m4f m4f-f32 m7" (the default) selects the builds.
# Needs: /usr/bin/rustc and /usr/bin/cargo (rustc-web, cargo-web), rust-web-src,
# gcc-arm-none-eabi, libnewlib-arm-none-eabi, qemu-system-arm; the host `flexarm` binary
# ($FLEXARM, default target/debug/flexarm) and the host firmware staticlib ($HOST_LIB, default
# target/firmware/release/libflexarm_rt_ffi.a; $HOST_LIB_F32, default target/firmware-f32/…, the
# f32 build the cargo tests make), all built by .ci/run before this.
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
cd "$root"
out="${1:-$root/target/mcu}"
mkdir -p "$out"
tgt="${CARGO_TARGET_DIR:-target}"
case "$tgt" in /*) ;; *) tgt="$root/$tgt" ;; esac
flexarm="${FLEXARM:-$tgt/debug/flexarm}"
host_lib_f64="${HOST_LIB:-$tgt/firmware/release/libflexarm_rt_ffi.a}"
host_lib_f32="${HOST_LIB_F32:-$tgt/firmware-f32/release/libflexarm_rt_ffi.a}"
fw="$root/examples/firmware"
inc="$root/crates/flexarm-rt-ffi/include"
scenarios=(hw-fig11-double-lead hw-double-lead-board hw-quintic-full-12bit hw-quintic-full-zvd-12bit)

# part  QEMU machine  QEMU cpu  cargo features  gcc flags | rustc flags
all_parts=(
    "m4f mps2-an386 cortex-m4 panic-handler -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 | -Ctarget-cpu=cortex-m4"
    "m4f-f32 mps2-an386 cortex-m4 panic-handler,f32 -DFLEXARM_RT_F32 -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 | -Ctarget-cpu=cortex-m4"
    "m7 mps2-an500 cortex-m7 panic-handler -mcpu=cortex-m7 -mfpu=fpv5-d16 | -Ctarget-cpu=cortex-m7"
)
wanted=" ${PARTS:-m4f m4f-f32 m7} "
parts=()
for spec in "${all_parts[@]}"; do
    case "$wanted" in *" ${spec%% *} "*) parts+=("$spec") ;; esac
done

build_lib() { # part rustflags features → path of the staticlib
    local part=$1 flags=$2 features=$3
    # Debian's cargo with its own rustc: its own target directory (not the rustup toolchain's
    # cache); RUSTC_BOOTSTRAP for -Zbuild-std; panic=abort as in the host firmware build.
    RUSTC_BOOTSTRAP=1 RUSTC=/usr/bin/rustc RUSTFLAGS="$flags" /usr/bin/cargo rustc --locked -q \
        -p flexarm-rt-ffi --release --lib --crate-type staticlib --features "$features" \
        --target thumbv7em-none-eabihf -Zbuild-std=core \
        --config 'profile.release.panic="abort"' --target-dir "$out/$part/cargo" >&2
    echo "$out/$part/cargo/thumbv7em-none-eabihf/release/libflexarm_rt_ffi.a"
}

# Flash (.text + .rodata + .data's load image) and RAM (.data + .bss) of one component of the
# linked image, from the linker map: the library's crates, the C side, newlib.
sizes() { # map file
    python3 - "$1" <<'PY'
import re, sys, collections
flash, ram = collections.Counter(), collections.Counter()
kind = None
pat = re.compile(r'^\s*(?:(\.\S+)\s+)?0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+)$')
pending = None
def component(path):
    m = re.search(r'\((\w+?)-[0-9a-f]+\..*\.o\)$', path)
    if 'libflexarm_rt_ffi.a' in path and m:
        return {'flexarm_rt': 'flexarm-rt', 'flexarm_rt_ffi': 'flexarm-rt-ffi', 'libm': 'libm (Rust)',
                'compiler_builtins': 'compiler-builtins', 'core': 'core'}.get(m.group(1), m.group(1))
    if 'libflexarm_rt_ffi.a' in path:
        return 'compiler-builtins' if 'compiler_builtins' in path else 'flexarm (other)'
    if path.endswith('firmware.o') or 'firmware' in path.split('/')[-1]: return 'firmware.c'
    if 'startup' in path: return 'startup.c'
    if 'libgcc' in path: return 'libgcc'
    return 'newlib (printf, semihosting)'
section = None
for line in open(sys.argv[1]):
    if line.startswith('.') and not line.startswith(' '):
        section = line.split()[0]
    s = line.rstrip('\n')
    if pending is not None:
        m = re.match(r'^\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+)$', s)
        if m:
            size, path = int(m.group(2), 16), m.group(3)
            (ram if section in ('.data', '.bss') else flash)[component(path)] += size
            if section == '.data':
                flash[component(path)] += size
        pending = None
        continue
    m = re.match(r'^ (\.\S+)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+)$', s)
    if m:
        size, path = int(m.group(3), 16), m.group(4)
        if section in ('.text', '.data', '.bss', '.ARM.exidx'):
            (ram if section in ('.data', '.bss') else flash)[component(path)] += size
            if section == '.data':
                flash[component(path)] += size
        continue
    if re.match(r'^ \.\S+$', s) and section in ('.text', '.data', '.bss'):
        pending = True
for c in sorted(set(flash) | set(ram), key=lambda c: -flash[c]):
    print(f"#   {c:32s} flash {flash[c]:7d} B   RAM {ram[c]:6d} B")
PY
}

status=0
for spec in "${parts[@]}"; do
    read -r part machine cpu features rest <<<"$spec"
    cflags="${rest%%|*}"
    rflags="${rest#*| }"
    lib=$(build_lib "$part" "$rflags" "$features")
    host_lib=$host_lib_f64
    hflags=()
    if [[ $features == *f32* ]]; then
        host_lib=$host_lib_f32
        hflags=(-DFLEXARM_RT_F32)
    fi
    for name in "${scenarios[@]}"; do
        d="$out/$part/$name"
        mkdir -p "$d"
        "$flexarm" export "examples/$name.toml" --out "$d/export" >/dev/null
        cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 "${hflags[@]}" -I"$inc" -I"$d/export" \
            "$fw/firmware.c" "$host_lib" -lm -o "$d/host"
        "$d/host" >"$d/host.csv"
        # shellcheck disable=SC2086
        arm-none-eabi-gcc $cflags -mthumb -mfloat-abi=hard -std=c99 -Wall -Wextra -Werror -O2 \
            -ffunction-sections -fdata-sections -DFLEXARM_MPS2 -I"$inc" -I"$d/export" -I"$fw/mps2" \
            -nostartfiles -T "$fw/mps2/mps2.ld" "$fw/mps2/startup.c" "$fw/firmware.c" "$lib" \
            --specs=rdimon.specs -lm -Wl,--gc-sections -Wl,--no-warn-execstack \
            -Wl,-Map="$d/firmware.map" -o "$d/firmware.elf"
        timeout 600 qemu-system-arm -M "$machine" -cpu "$cpu" -nographic -monitor none \
            -serial none -semihosting-config enable=on,target=native -icount shift=0 \
            -kernel "$d/firmware.elf" >"$d/qemu.out"
        grep -v '^#' "$d/qemu.out" >"$d/qemu.csv" || true
        if cmp -s "$d/qemu.csv" "$d/host.csv"; then
            verdict="equal to the host build ($(($(wc -l <"$d/host.csv") - 1)) ticks, every byte)"
        else
            verdict="DIFFERS from the host build: $(cmp "$d/qemu.csv" "$d/host.csv" 2>&1 | head -1)"
            status=1
        fi
        printf '%s %s: %s\n' "$part" "$name" "$verdict"
        grep '^#' "$d/qemu.out" | sed "s/^# /#   /"
    done
    printf '# %s image (%s): flash and RAM by component\n' "$part" "${scenarios[0]}"
    sizes "$out/$part/${scenarios[0]}/firmware.map"
done
exit $status
