"""The macOS binaries of every shipped FMU, read with a Mach-O reader
(macholib), since no Mac is here to run them: FMI 2.0's darwin64 is one
universal file of an x86_64 and an arm64 slice, FMI 3.0's x86_64-darwin
and aarch64-darwin are those slices byte for byte. Each slice is a dylib
for macOS 11.0 or older, loads only the system's libraries, is named
@rpath/<model identifier>.dylib, exports exactly the FMI functions the
Linux library exports, and the arm64 slice carries an ad-hoc signature
whose page hashes match its bytes (arm64 macOS refuses unsigned code); the
page hashes are recomputed here from the format's layout, independently
of the linker that wrote them."""

import hashlib
import struct
import subprocess
import tempfile
import zipfile

import pytest

from conftest import MODELS

macholib = pytest.importorskip("macholib")
from macholib.MachO import MachO  # noqa: E402
from macholib.SymbolTable import SymbolTable  # noqa: E402

CPU_X86_64, CPU_ARM64 = 0x01000007, 0x0100000C
MH_DYLIB, PLATFORM_MACOS = 6, 1
CSMAGIC_EMBEDDED_SIGNATURE, CSMAGIC_CODEDIRECTORY = 0xFADE0CC0, 0xFADE0C02
CS_ADHOC, CS_HASHTYPE_SHA256 = 0x2, 2
SYSTEM_FOLDERS = ("/usr/lib/", "/System/Library/")


def members(fmu):
    with zipfile.ZipFile(fmu) as z:
        return {n: z.read(n) for n in z.namelist() if n.startswith("binaries/")}


def linux_exports(fmu, model, tmp_path):
    with zipfile.ZipFile(fmu) as z:
        library = z.extract(f"binaries/linux64/{model}.so", tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", library], check=True, capture_output=True, text=True).stdout
    return sorted(line.split()[-1] for line in out.splitlines() if line.strip())


def fat_slices(data):
    """The slices of a universal Mach-O by CPU type (the fat header is
    big-endian: magic, count, then cputype, cpusubtype, offset, size,
    align per slice)."""
    magic, count = struct.unpack_from(">II", data, 0)
    assert magic == 0xCAFEBABE, "not a universal binary"
    slices = {}
    for i in range(count):
        cputype, _, offset, size, align = struct.unpack_from(">iiIII", data, 8 + 20 * i)
        assert offset % (1 << align) == 0
        slices[cputype] = data[offset:offset + size]
    return slices


def load_commands(data):
    """(cputype, filetype, {command name: [values]}, exported symbols) of a
    thin Mach-O."""
    with tempfile.NamedTemporaryFile(suffix=".dylib") as f:
        f.write(data)
        f.flush()
        macho = MachO(f.name)
        header = macho.headers[0]
        commands = {}
        for lc, cmd, payload in header.commands:
            commands.setdefault(lc.get_cmd_name(), []).append((cmd, payload))
        symbols = sorted(name.decode() for _, name in SymbolTable(macho, header).extdefsyms)
    return header.header.cputype, header.header.filetype, commands, symbols


def check_signature(data, commands):
    """The embedded ad-hoc signature: a CodeDirectory whose SHA-256 page
    hashes are those of the bytes up to the signature."""
    (cmd, _), = commands["LC_CODE_SIGNATURE"]
    blob = data[cmd.dataoff:cmd.dataoff + cmd.datasize]
    magic, _, count = struct.unpack_from(">III", blob, 0)
    assert magic == CSMAGIC_EMBEDDED_SIGNATURE
    directories = []
    for i in range(count):
        _, offset = struct.unpack_from(">II", blob, 12 + 8 * i)
        if struct.unpack_from(">I", blob, offset)[0] == CSMAGIC_CODEDIRECTORY:
            directories.append(offset)
    assert directories, "no CodeDirectory"
    cd = directories[0]
    (_, _, _, flags, hash_offset, _, _, n_code, code_limit, hash_size, hash_type, _, page_log2) = \
        struct.unpack_from(">IIIIIIIIIBBBB", blob, cd)
    assert flags & CS_ADHOC, "not an ad-hoc signature"
    assert hash_type == CS_HASHTYPE_SHA256 and hash_size == 32
    assert code_limit == cmd.dataoff, "the signature covers the file up to itself"
    page = 1 << page_log2
    assert n_code == -(-code_limit // page)
    for i in range(n_code):
        stored = blob[cd + hash_offset + 32 * i:cd + hash_offset + 32 * (i + 1)]
        assert stored == hashlib.sha256(data[i * page:min((i + 1) * page, code_limit)]).digest(), f"page {i}"


@pytest.mark.parametrize("model", MODELS)
def test_each_fmu_carries_macos_binaries_that_would_load(fmu, model, tmp_path):
    fmi2 = members(fmu.parent / f"{model}.fmu")
    fmi3 = members(fmu.parent / "fmi3" / f"{model}.fmu")
    universal = fmi2[f"binaries/darwin64/{model}.dylib"]
    slices = fat_slices(universal)
    assert set(slices) == {CPU_X86_64, CPU_ARM64}
    assert fmi3[f"binaries/x86_64-darwin/{model}.dylib"] == slices[CPU_X86_64]
    assert fmi3[f"binaries/aarch64-darwin/{model}.dylib"] == slices[CPU_ARM64]
    expected = ["_" + s for s in linux_exports(fmu.parent / f"{model}.fmu", model, tmp_path)]
    assert len(expected) == 44 + 75
    for cpu, data in slices.items():
        cputype, filetype, commands, symbols = load_commands(data)
        assert (cputype, filetype) == (cpu, MH_DYLIB)
        (build, _), = commands["LC_BUILD_VERSION"]
        assert build.platform == PLATFORM_MACOS
        assert (build.minos >> 16, (build.minos >> 8) & 0xFF) <= (11, 0), hex(build.minos)
        (_, name), = commands["LC_ID_DYLIB"]
        assert name.rstrip(b"\0").decode() == f"@rpath/{model}.dylib"
        loaded = [p.rstrip(b"\0").decode() for _, p in commands.get("LC_LOAD_DYLIB", [])]
        assert loaded and all(p.startswith(SYSTEM_FOLDERS) for p in loaded), loaded
        assert "/usr/lib/libSystem.B.dylib" in loaded
        assert symbols == expected, sorted(set(symbols) ^ set(expected))[:10]
        if cpu == CPU_ARM64:
            check_signature(data, commands)


def test_a_damaged_page_fails_the_signature_check(fmu):
    """The check can fail: one byte of the arm64 slice's code changed."""
    universal = members(fmu.parent / "KneeController.fmu")["binaries/darwin64/KneeController.dylib"]
    data = bytearray(fat_slices(universal)[CPU_ARM64])
    _, _, commands, _ = load_commands(bytes(data))
    data[0x4000 + 7] ^= 0xFF
    with pytest.raises(AssertionError, match="page"):
        check_signature(bytes(data), commands)
