/* Test-only stand-in for Windows' bcryptprimitives.dll, built with MinGW-w64 and placed next to
 * the win64 test master: the Rust standard library in the FMU's DLL imports ProcessPrng from
 * bcryptprimitives.dll (Windows 10 and later have it); Wine 8 lacks that export. This forwards
 * to BCryptGenRandom (bcrypt.dll, which Wine implements). Never packed into the FMU. */
#include <windows.h>
#include <bcrypt.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG chunk = len > 0x10000000 ? 0x10000000 : (ULONG)len;
        if (BCryptGenRandom(NULL, data, chunk, BCRYPT_USE_SYSTEM_PREFERRED_RNG) != 0) return FALSE;
        data += chunk;
        len -= chunk;
    }
    return TRUE;
}
