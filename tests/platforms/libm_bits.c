/* Prints the bits of exp, log and sqrt on 10^6 pseudo-random arguments in [-10, 10] (log and
 * sqrt on |x| + 1e-3), one "name hex" line each: built natively and with MinGW-w64 (run under
 * Wine), the two outputs show where glibc's and the Windows C runtime's results differ. The
 * README's Platforms section gives the command and the counts. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

int main(void) {
    const char *names[] = {"exp", "log", "sqrt"};
    for (int f = 0; f < 3; f++) {
        uint64_t s = 88172645463325252ull; /* xorshift64: the same arguments on both builds */
        for (int i = 0; i < 1000000; i++) {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            double x = (double)(s >> 11) * (1.0 / 9007199254740992.0) * 20.0 - 10.0;
            double y = f == 0 ? exp(x) : f == 1 ? log(fabs(x) + 1e-3) : sqrt(fabs(x) + 1e-3);
            uint64_t b;
            memcpy(&b, &y, sizeof b);
            printf("%s %016llx\n", names[f], (unsigned long long)b);
        }
    }
    return 0;
}
