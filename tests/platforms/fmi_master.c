/* A small FMI 2.0 Co-Simulation master in portable C, for running one FMU binary on one
 * platform: built natively (gcc, linux64) and with MinGW-w64 (win64, run under Wine) by
 * harness/tests/platforms.rs, so both binaries run the same plan and their outputs compare.
 *
 *   fmi_master LIBRARY PLAN OUT
 *
 * PLAN (text, whitespace-separated; written by the test from a golden case):
 *   guid G
 *   real VR VALUE | int VR VALUE       start values (any number of lines)
 *   inputs K VR_1 .. VR_K
 *   outputs M VR_1 .. VR_M
 *   steps N H EVERY T0 TSTOP
 *   then N rows of K numbers: the inputs at t_k = T0 + k*H, set before fmi2DoStep k
 *        (row 0 is also set in initialization mode).
 * OUT: one row "t y_1 .. y_M" (%.17g, exact round trip) at t0 and after every EVERY-th step.
 *
 * Besides instantiate / set / step / get / terminate / free, it exercises the state API: at
 * the middle step it takes fmi2GetFMUstate and serializes it; after the run it deserializes
 * that state, sets it, re-runs the second half and requires the same outputs bit for bit.
 * Exit status: 0 ok, 2 usage or plan error, 3 an FMI call failed, 4 the replay differed. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE lib_t;
#define LIB_OPEN(p) LoadLibraryA(p)
#define LIB_SYM(l, s) ((void *)GetProcAddress((l), (s)))
#define LIB_CLOSE(l) FreeLibrary(l)
#else
#include <dlfcn.h>
typedef void *lib_t;
#define LIB_OPEN(p) dlopen((p), RTLD_NOW | RTLD_LOCAL)
#define LIB_SYM(l, s) dlsym((l), (s))
#define LIB_CLOSE(l) dlclose(l)
#endif

/* The FMI 2.0 types this master uses (fmi2TypesPlatform.h, fmi2FunctionTypes.h). */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Byte;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Fmi2Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String, const fmi2CallbackFunctions *,
                                     fmi2Boolean, fmi2Boolean);
typedef void (*Fmi2FreeInstance)(fmi2Component);
typedef fmi2Status (*Fmi2SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*Fmi2Simple)(fmi2Component);
typedef fmi2Status (*Fmi2SetReal)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*Fmi2GetReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*Fmi2SetInteger)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Integer *);
typedef fmi2Status (*Fmi2DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*Fmi2GetState)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*Fmi2SetState)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*Fmi2FreeState)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*Fmi2StateSize)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*Fmi2Serialize)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
typedef fmi2Status (*Fmi2Deserialize)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);
typedef const char *(*Fmi2GetVersion)(void);

static void logger(fmi2ComponentEnvironment env, fmi2String inst, fmi2Status st, fmi2String cat, fmi2String msg, ...) {
    (void)env;
    va_list ap;
    va_start(ap, msg);
    fprintf(stderr, "[%s %d %s] ", inst ? inst : "?", (int)st, cat ? cat : "");
    vfprintf(stderr, msg, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static void die(int code, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fputs("fmi_master: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(code);
}

static void *sym(lib_t lib, const char *name) {
    void *p = LIB_SYM(lib, name);
    if (!p) die(3, "the library does not export %s", name);
    return p;
}

#define CHECK(call, what)                                                                                           \
    do {                                                                                                            \
        fmi2Status s_ = (call);                                                                                     \
        if (s_ != fmi2OK) die(3, "%s returned status %d", what, (int)s_);                                           \
    } while (0)

static void expect(FILE *f, const char *word) {
    char buf[64];
    if (fscanf(f, "%63s", buf) != 1 || strcmp(buf, word) != 0) die(2, "plan: expected `%s`", word);
}

int main(int argc, char **argv) {
    if (argc != 4) die(2, "usage: fmi_master LIBRARY PLAN OUT");
    FILE *plan = fopen(argv[2], "r");
    if (!plan) die(2, "cannot open the plan %s", argv[2]);
    char guid[256];
    expect(plan, "guid");
    if (fscanf(plan, "%255s", guid) != 1) die(2, "plan: no guid");

    size_t n_real = 0, n_int = 0, k_in = 0, m_out = 0;
    fmi2ValueReference real_vr[64], int_vr[64], *in_vr, *out_vr;
    fmi2Real real_v[64];
    fmi2Integer int_v[64];
    char word[64];
    for (;;) {
        if (fscanf(plan, "%63s", word) != 1) die(2, "plan: ended before `inputs`");
        if (strcmp(word, "inputs") == 0) break;
        if (strcmp(word, "real") == 0 && n_real < 64) {
            if (fscanf(plan, "%u %lf", &real_vr[n_real], &real_v[n_real]) != 2) die(2, "plan: bad real start value");
            n_real++;
        } else if (strcmp(word, "int") == 0 && n_int < 64) {
            if (fscanf(plan, "%u %d", &int_vr[n_int], &int_v[n_int]) != 2) die(2, "plan: bad int start value");
            n_int++;
        } else {
            die(2, "plan: unexpected `%s`", word);
        }
    }
    if (fscanf(plan, "%zu", &k_in) != 1 || k_in > 64) die(2, "plan: bad input count");
    in_vr = malloc((k_in + 1) * sizeof *in_vr);
    for (size_t i = 0; i < k_in; i++)
        if (fscanf(plan, "%u", &in_vr[i]) != 1) die(2, "plan: bad input reference");
    expect(plan, "outputs");
    if (fscanf(plan, "%zu", &m_out) != 1 || m_out == 0 || m_out > 64) die(2, "plan: bad output count");
    out_vr = malloc(m_out * sizeof *out_vr);
    for (size_t i = 0; i < m_out; i++)
        if (fscanf(plan, "%u", &out_vr[i]) != 1) die(2, "plan: bad output reference");
    size_t n, every;
    double h, t0, tstop;
    expect(plan, "steps");
    if (fscanf(plan, "%zu %lf %zu %lf %lf", &n, &h, &every, &t0, &tstop) != 5 || n < 2 || every == 0)
        die(2, "plan: bad steps line");
    double *u = malloc((n * k_in + 1) * sizeof *u);
    for (size_t i = 0; i < n * k_in; i++)
        if (fscanf(plan, "%lf", &u[i]) != 1) die(2, "plan: input row %zu is short", i / k_in);
    fclose(plan);

    lib_t lib = LIB_OPEN(argv[1]);
    if (!lib) die(3, "cannot load %s", argv[1]);
    Fmi2Instantiate instantiate = (Fmi2Instantiate)sym(lib, "fmi2Instantiate");
    Fmi2FreeInstance free_instance = (Fmi2FreeInstance)sym(lib, "fmi2FreeInstance");
    Fmi2SetupExperiment setup = (Fmi2SetupExperiment)sym(lib, "fmi2SetupExperiment");
    Fmi2Simple enter_init = (Fmi2Simple)sym(lib, "fmi2EnterInitializationMode");
    Fmi2Simple exit_init = (Fmi2Simple)sym(lib, "fmi2ExitInitializationMode");
    Fmi2Simple terminate = (Fmi2Simple)sym(lib, "fmi2Terminate");
    Fmi2SetReal set_real = (Fmi2SetReal)sym(lib, "fmi2SetReal");
    Fmi2GetReal get_real = (Fmi2GetReal)sym(lib, "fmi2GetReal");
    Fmi2SetInteger set_int = (Fmi2SetInteger)sym(lib, "fmi2SetInteger");
    Fmi2DoStep do_step = (Fmi2DoStep)sym(lib, "fmi2DoStep");
    Fmi2GetState get_state = (Fmi2GetState)sym(lib, "fmi2GetFMUstate");
    Fmi2SetState set_state = (Fmi2SetState)sym(lib, "fmi2SetFMUstate");
    Fmi2FreeState free_state = (Fmi2FreeState)sym(lib, "fmi2FreeFMUstate");
    Fmi2StateSize state_size = (Fmi2StateSize)sym(lib, "fmi2SerializedFMUstateSize");
    Fmi2Serialize serialize = (Fmi2Serialize)sym(lib, "fmi2SerializeFMUstate");
    Fmi2Deserialize deserialize = (Fmi2Deserialize)sym(lib, "fmi2DeSerializeFMUstate");
    Fmi2GetVersion version = (Fmi2GetVersion)sym(lib, "fmi2GetVersion");
    if (strcmp(version(), "2.0") != 0) die(3, "fmi2GetVersion returned %s", version());

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("master", fmi2CoSimulation, guid, "", &cb, 0, 0);
    if (!c) die(3, "fmi2Instantiate returned NULL");
    if (n_real) CHECK(set_real(c, real_vr, n_real, real_v), "fmi2SetReal (start values)");
    if (n_int) CHECK(set_int(c, int_vr, n_int, int_v), "fmi2SetInteger (start values)");
    CHECK(setup(c, 0, 0.0, t0, 1, tstop), "fmi2SetupExperiment");
    CHECK(enter_init(c), "fmi2EnterInitializationMode");
    if (k_in) CHECK(set_real(c, in_vr, k_in, u), "fmi2SetReal (inputs, initialization)");
    CHECK(exit_init(c), "fmi2ExitInitializationMode");

    size_t rows = n / every + 1, width = m_out + 1;
    double *y = malloc(rows * width * sizeof *y), *replay = malloc(rows * width * sizeof *y);
    y[0] = t0;
    CHECK(get_real(c, out_vr, m_out, y + 1), "fmi2GetReal");
    size_t mid = (n / 2 / every) * every; /* a recorded step, so the replay starts on a row */
    fmi2Byte *blob = NULL;
    size_t blob_len = 0;
    for (size_t k = 0; k < n; k++) {
        if (k == mid) {
            fmi2FMUstate s = NULL;
            CHECK(get_state(c, &s), "fmi2GetFMUstate");
            CHECK(state_size(c, s, &blob_len), "fmi2SerializedFMUstateSize");
            blob = malloc(blob_len);
            CHECK(serialize(c, s, blob, blob_len), "fmi2SerializeFMUstate");
            CHECK(free_state(c, &s), "fmi2FreeFMUstate");
        }
        if (k_in) CHECK(set_real(c, in_vr, k_in, u + k * k_in), "fmi2SetReal (inputs)");
        CHECK(do_step(c, t0 + (double)k * h, h, 1), "fmi2DoStep");
        if ((k + 1) % every == 0) {
            double *row = y + ((k + 1) / every) * width;
            row[0] = t0 + (double)(k + 1) * h;
            CHECK(get_real(c, out_vr, m_out, row + 1), "fmi2GetReal");
        }
    }

    /* Replay the second half from the serialized state. */
    fmi2FMUstate s = NULL;
    CHECK(deserialize(c, blob, blob_len, &s), "fmi2DeSerializeFMUstate");
    CHECK(set_state(c, s), "fmi2SetFMUstate");
    CHECK(free_state(c, &s), "fmi2FreeFMUstate");
    for (size_t k = mid; k < n; k++) {
        if (k_in) CHECK(set_real(c, in_vr, k_in, u + k * k_in), "fmi2SetReal (inputs, replay)");
        CHECK(do_step(c, t0 + (double)k * h, h, 1), "fmi2DoStep (replay)");
        if ((k + 1) % every == 0) {
            double *row = replay + ((k + 1) / every) * width;
            row[0] = t0 + (double)(k + 1) * h;
            CHECK(get_real(c, out_vr, m_out, row + 1), "fmi2GetReal (replay)");
        }
    }
    size_t first = mid / every + 1;
    if (memcmp(y + first * width, replay + first * width, (rows - first) * width * sizeof *y) != 0)
        die(4, "the replay from the serialized state at t = %.17g differs from the first run", t0 + (double)mid * h);
    CHECK(terminate(c), "fmi2Terminate");
    free_instance(c);
    LIB_CLOSE(lib);

    FILE *out = fopen(argv[3], "w");
    if (!out) die(2, "cannot write %s", argv[3]);
    for (size_t r = 0; r < rows; r++) {
        for (size_t j = 0; j < width; j++) fprintf(out, j ? " %.17g" : "%.17g", y[r * width + j]);
        fputc('\n', out);
    }
    fclose(out);
    fprintf(stderr, "fmi_master: %zu steps, %zu rows; replay of %zu rows from a %zu-byte serialized state: identical\n",
            n, rows, rows - first, blob_len);
    free(blob);
    free(y);
    free(replay);
    free(u);
    free(in_vr);
    free(out_vr);
    return 0;
}
