/*
 * Test harness only, for Wine 8 (Debian 12), which lacks bcryptprimitives.dll.
 * Windows 10 and later ship it; Rust's standard library imports ProcessPrng
 * from it. This stub provides ProcessPrng on top of RtlGenRandom (advapi32's
 * SystemFunction036) so that the FMU's DLL loads under Wine. It is placed
 * next to the test importer, never packaged in the FMU.
 *
 *   x86_64-w64-mingw32-gcc -shared -o bcryptprimitives.dll bcryptprimitives_stub.c -ladvapi32
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
