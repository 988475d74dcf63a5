/* A small FMI Co-Simulation master in portable C, for running one FMU binary on one platform
 * through its FMI 2.0 or its FMI 3.0 functions: built natively (gcc, linux64) and with MinGW-w64
 * (win64, run under Wine) by harness/tests/platforms.rs, so every binary and both versions run
 * the same plan and their outputs compare.
 *
 *   fmi_master 2|3 LIBRARY PLAN OUT
 *
 * PLAN (text, whitespace-separated; written by the test from a golden case):
 *   guid G                              the GUID (FMI 2.0) / instantiation token (FMI 3.0)
 *   real VR V | int VR V | enum VR V | bool VR V
 *                                       start values (any number of lines): Real/Float64,
 *                                       Integer/Int32, an enumeration (fmi2SetInteger,
 *                                       fmi3SetInt64), Boolean (0 or 1)
 *   inputs K VR_1 .. VR_K
 *   outputs M VR_1 .. VR_M
 *   steps N H EVERY T0 TSTOP
 *   then N rows of K numbers: the inputs at t_k = T0 + k*H, set before DoStep k
 *        (row 0 is also set in initialization mode).
 * OUT: one row "t y_1 .. y_M" (%.17g, exact round trip) at t0 and after every EVERY-th step.
 *
 * Besides instantiate / set / step / get / terminate / free, it exercises the state API: at
 * the middle step it takes the FMU state and serializes it; after the run it deserializes
 * that state, sets it, re-runs the second half and requires the same outputs bit for bit.
 * Exit status: 0 ok, 2 usage or plan error, 3 an FMI call failed, 4 the replay differed. */
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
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

#define MAX_START 64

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

/* The FMI 3.0 types this master uses (fmi3PlatformTypes.h, fmi3FunctionTypes.h). */
typedef void *fmi3Instance;
typedef void *fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef bool fmi3Boolean;
typedef uint8_t fmi3Byte;
typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef void (*fmi3LogMessageCallback)(void *, fmi3Status, const char *, const char *);

static void logger2(fmi2ComponentEnvironment env, fmi2String inst, fmi2Status st, fmi2String cat, fmi2String msg, ...) {
    (void)env;
    va_list ap;
    va_start(ap, msg);
    fprintf(stderr, "[%s %d %s] ", inst ? inst : "?", (int)st, cat ? cat : "");
    vfprintf(stderr, msg, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static void logger3(void *env, fmi3Status st, const char *cat, const char *msg) {
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", (int)st, cat ? cat : "", msg ? msg : "");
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

static lib_t lib;

static void *sym(const char *name) {
    void *p = LIB_SYM(lib, name);
    if (!p) die(3, "the library does not export %s", name);
    return p;
}

#define CHECK(call, what)                                                                                           \
    do {                                                                                                            \
        int s_ = (int)(call);                                                                                       \
        if (s_ != 0) die(3, "%s returned status %d", what, s_);                                                     \
    } while (0)

/* What the run needs, for either version. */
typedef struct {
    void (*instantiate)(const char *guid);
    void (*set)(char kind, unsigned vr, double v); /* kind: r, i, e, b */
    void (*set_reals)(const unsigned *vr, size_t n, const double *v);
    void (*init)(double t0, double tstop, const unsigned *in_vr, size_t k, const double *u);
    void (*step)(double t, double h);
    void (*get_reals)(const unsigned *vr, size_t n, double *out);
    size_t (*save)(char **blob); /* get the state, serialize it, free it */
    void (*restore)(const char *blob, size_t n);
    void (*finish)(void); /* terminate and free */
} Master;

/* ---- FMI 2.0 ---------------------------------------------------------------------------- */
static fmi2Component c2;
static fmi2CallbackFunctions cb2 = {logger2, calloc, free, NULL, NULL};

static void i2(const char *guid) {
    typedef const char *(*V)(void);
    if (strcmp(((V)sym("fmi2GetVersion"))(), "2.0") != 0) die(3, "fmi2GetVersion is not 2.0");
    typedef fmi2Component (*I)(fmi2String, fmi2Type, fmi2String, fmi2String, const fmi2CallbackFunctions *, fmi2Boolean,
                               fmi2Boolean);
    c2 = ((I)sym("fmi2Instantiate"))("master", fmi2CoSimulation, guid, "", &cb2, 0, 0);
    if (!c2) die(3, "fmi2Instantiate returned NULL");
}
static void set2(char kind, unsigned vr, double v) {
    fmi2ValueReference r = vr;
    if (kind == 'r') {
        typedef fmi2Status (*S)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
        CHECK(((S)sym("fmi2SetReal"))(c2, &r, 1, &v), "fmi2SetReal (start value)");
    } else if (kind == 'b') {
        fmi2Boolean b = v != 0.0;
        typedef fmi2Status (*S)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Boolean *);
        CHECK(((S)sym("fmi2SetBoolean"))(c2, &r, 1, &b), "fmi2SetBoolean (start value)");
    } else { /* FMI 2.0 reads and writes enumerations as Integer */
        fmi2Integer i = (fmi2Integer)v;
        typedef fmi2Status (*S)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Integer *);
        CHECK(((S)sym("fmi2SetInteger"))(c2, &r, 1, &i), "fmi2SetInteger (start value)");
    }
}
static void reals2(const unsigned *vr, size_t n, const double *v) {
    typedef fmi2Status (*S)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
    if (n) CHECK(((S)sym("fmi2SetReal"))(c2, vr, n, v), "fmi2SetReal (inputs)");
}
static void init2(double t0, double tstop, const unsigned *in_vr, size_t k, const double *u) {
    typedef fmi2Status (*Setup)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
    typedef fmi2Status (*Simple)(fmi2Component);
    CHECK(((Setup)sym("fmi2SetupExperiment"))(c2, 0, 0.0, t0, 1, tstop), "fmi2SetupExperiment");
    CHECK(((Simple)sym("fmi2EnterInitializationMode"))(c2), "fmi2EnterInitializationMode");
    reals2(in_vr, k, u);
    CHECK(((Simple)sym("fmi2ExitInitializationMode"))(c2), "fmi2ExitInitializationMode");
}
static void step2(double t, double h) {
    typedef fmi2Status (*D)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    CHECK(((D)sym("fmi2DoStep"))(c2, t, h, 1), "fmi2DoStep");
}
static void get2(const unsigned *vr, size_t n, double *out) {
    typedef fmi2Status (*G)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
    CHECK(((G)sym("fmi2GetReal"))(c2, vr, n, out), "fmi2GetReal");
}
static size_t save2(char **blob) {
    typedef fmi2Status (*Get)(fmi2Component, fmi2FMUstate *);
    typedef fmi2Status (*Size)(fmi2Component, fmi2FMUstate, size_t *);
    typedef fmi2Status (*Ser)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
    typedef fmi2Status (*Free)(fmi2Component, fmi2FMUstate *);
    fmi2FMUstate s = NULL;
    size_t n = 0;
    CHECK(((Get)sym("fmi2GetFMUstate"))(c2, &s), "fmi2GetFMUstate");
    CHECK(((Size)sym("fmi2SerializedFMUstateSize"))(c2, s, &n), "fmi2SerializedFMUstateSize");
    *blob = malloc(n);
    CHECK(((Ser)sym("fmi2SerializeFMUstate"))(c2, s, *blob, n), "fmi2SerializeFMUstate");
    CHECK(((Free)sym("fmi2FreeFMUstate"))(c2, &s), "fmi2FreeFMUstate");
    return n;
}
static void restore2(const char *blob, size_t n) {
    typedef fmi2Status (*De)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);
    typedef fmi2Status (*Set)(fmi2Component, fmi2FMUstate);
    typedef fmi2Status (*Free)(fmi2Component, fmi2FMUstate *);
    fmi2FMUstate s = NULL;
    CHECK(((De)sym("fmi2DeSerializeFMUstate"))(c2, blob, n, &s), "fmi2DeSerializeFMUstate");
    CHECK(((Set)sym("fmi2SetFMUstate"))(c2, s), "fmi2SetFMUstate");
    CHECK(((Free)sym("fmi2FreeFMUstate"))(c2, &s), "fmi2FreeFMUstate");
}
static void finish2(void) {
    typedef fmi2Status (*Simple)(fmi2Component);
    typedef void (*F)(fmi2Component);
    CHECK(((Simple)sym("fmi2Terminate"))(c2), "fmi2Terminate");
    ((F)sym("fmi2FreeInstance"))(c2);
}

/* ---- FMI 3.0 ---------------------------------------------------------------------------- */
static fmi3Instance c3;

static void i3(const char *guid) {
    typedef const char *(*V)(void);
    if (strcmp(((V)sym("fmi3GetVersion"))(), "3.0") != 0) die(3, "fmi3GetVersion is not 3.0");
    typedef fmi3Instance (*I)(const char *, const char *, const char *, fmi3Boolean, fmi3Boolean, fmi3Boolean,
                              fmi3Boolean, const fmi3ValueReference *, size_t, void *, fmi3LogMessageCallback, void *);
    /* Logging on, then everything but the status messages off (FMI 3.0 logs nothing with
     * loggingOn = false, not even errors). */
    c3 = ((I)sym("fmi3InstantiateCoSimulation"))("master", guid, NULL, false, true, false, false, NULL, 0, NULL, logger3,
                                                  NULL);
    if (!c3) die(3, "fmi3InstantiateCoSimulation returned NULL");
    typedef fmi3Status (*L)(fmi3Instance, fmi3Boolean, size_t, const char *const *);
    const char *quiet[] = {"logAll", "logEvents"};
    CHECK(((L)sym("fmi3SetDebugLogging"))(c3, false, 2, quiet), "fmi3SetDebugLogging");
}
static void set3(char kind, unsigned vr, double v) {
    fmi3ValueReference r = vr;
    if (kind == 'r') {
        typedef fmi3Status (*S)(fmi3Instance, const fmi3ValueReference *, size_t, const double *, size_t);
        CHECK(((S)sym("fmi3SetFloat64"))(c3, &r, 1, &v, 1), "fmi3SetFloat64 (start value)");
    } else if (kind == 'b') {
        fmi3Boolean b = v != 0.0;
        typedef fmi3Status (*S)(fmi3Instance, const fmi3ValueReference *, size_t, const fmi3Boolean *, size_t);
        CHECK(((S)sym("fmi3SetBoolean"))(c3, &r, 1, &b, 1), "fmi3SetBoolean (start value)");
    } else if (kind == 'e') {
        int64_t e = (int64_t)v;
        typedef fmi3Status (*S)(fmi3Instance, const fmi3ValueReference *, size_t, const int64_t *, size_t);
        CHECK(((S)sym("fmi3SetInt64"))(c3, &r, 1, &e, 1), "fmi3SetInt64 (start value)");
    } else {
        int32_t i = (int32_t)v;
        typedef fmi3Status (*S)(fmi3Instance, const fmi3ValueReference *, size_t, const int32_t *, size_t);
        CHECK(((S)sym("fmi3SetInt32"))(c3, &r, 1, &i, 1), "fmi3SetInt32 (start value)");
    }
}
static void reals3(const unsigned *vr, size_t n, const double *v) {
    typedef fmi3Status (*S)(fmi3Instance, const fmi3ValueReference *, size_t, const double *, size_t);
    if (n) CHECK(((S)sym("fmi3SetFloat64"))(c3, vr, n, v, n), "fmi3SetFloat64 (inputs)");
}
static void init3(double t0, double tstop, const unsigned *in_vr, size_t k, const double *u) {
    typedef fmi3Status (*E)(fmi3Instance, fmi3Boolean, double, double, fmi3Boolean, double);
    typedef fmi3Status (*Simple)(fmi3Instance);
    CHECK(((E)sym("fmi3EnterInitializationMode"))(c3, false, 0.0, t0, true, tstop), "fmi3EnterInitializationMode");
    reals3(in_vr, k, u);
    CHECK(((Simple)sym("fmi3ExitInitializationMode"))(c3), "fmi3ExitInitializationMode");
}
static void step3(double t, double h) {
    typedef fmi3Status (*D)(fmi3Instance, double, double, fmi3Boolean, fmi3Boolean *, fmi3Boolean *, fmi3Boolean *,
                            double *);
    fmi3Boolean event = true, terminate = true, early = true;
    double last = -1.0;
    CHECK(((D)sym("fmi3DoStep"))(c3, t, h, true, &event, &terminate, &early, &last), "fmi3DoStep");
    if (event || terminate || early || last != last) die(3, "fmi3DoStep at t = %.17g: unexpected out-arguments", t);
}
static void get3(const unsigned *vr, size_t n, double *out) {
    typedef fmi3Status (*G)(fmi3Instance, const fmi3ValueReference *, size_t, double *, size_t);
    CHECK(((G)sym("fmi3GetFloat64"))(c3, vr, n, out, n), "fmi3GetFloat64");
}
static size_t save3(char **blob) {
    typedef fmi3Status (*Get)(fmi3Instance, fmi3FMUState *);
    typedef fmi3Status (*Size)(fmi3Instance, fmi3FMUState, size_t *);
    typedef fmi3Status (*Ser)(fmi3Instance, fmi3FMUState, fmi3Byte *, size_t);
    typedef fmi3Status (*Free)(fmi3Instance, fmi3FMUState *);
    fmi3FMUState s = NULL;
    size_t n = 0;
    CHECK(((Get)sym("fmi3GetFMUState"))(c3, &s), "fmi3GetFMUState");
    CHECK(((Size)sym("fmi3SerializedFMUStateSize"))(c3, s, &n), "fmi3SerializedFMUStateSize");
    *blob = malloc(n);
    CHECK(((Ser)sym("fmi3SerializeFMUState"))(c3, s, (fmi3Byte *)*blob, n), "fmi3SerializeFMUState");
    CHECK(((Free)sym("fmi3FreeFMUState"))(c3, &s), "fmi3FreeFMUState");
    return n;
}
static void restore3(const char *blob, size_t n) {
    typedef fmi3Status (*De)(fmi3Instance, const fmi3Byte *, size_t, fmi3FMUState *);
    typedef fmi3Status (*Set)(fmi3Instance, fmi3FMUState);
    typedef fmi3Status (*Free)(fmi3Instance, fmi3FMUState *);
    fmi3FMUState s = NULL;
    CHECK(((De)sym("fmi3DeserializeFMUState"))(c3, (const fmi3Byte *)blob, n, &s), "fmi3DeserializeFMUState");
    CHECK(((Set)sym("fmi3SetFMUState"))(c3, s), "fmi3SetFMUState");
    CHECK(((Free)sym("fmi3FreeFMUState"))(c3, &s), "fmi3FreeFMUState");
}
static void finish3(void) {
    typedef fmi3Status (*Simple)(fmi3Instance);
    typedef void (*F)(fmi3Instance);
    CHECK(((Simple)sym("fmi3Terminate"))(c3), "fmi3Terminate");
    ((F)sym("fmi3FreeInstance"))(c3);
}

static const Master FMI2 = {i2, set2, reals2, init2, step2, get2, save2, restore2, finish2};
static const Master FMI3 = {i3, set3, reals3, init3, step3, get3, save3, restore3, finish3};

static void expect(FILE *f, const char *word) {
    char buf[64];
    if (fscanf(f, "%63s", buf) != 1 || strcmp(buf, word) != 0) die(2, "plan: expected `%s`", word);
}

int main(int argc, char **argv) {
    if (argc != 5 || (strcmp(argv[1], "2") != 0 && strcmp(argv[1], "3") != 0))
        die(2, "usage: fmi_master 2|3 LIBRARY PLAN OUT");
    const Master *m = argv[1][0] == '2' ? &FMI2 : &FMI3;
    FILE *plan = fopen(argv[3], "r");
    if (!plan) die(2, "cannot open the plan %s", argv[3]);
    char guid[256];
    expect(plan, "guid");
    if (fscanf(plan, "%255s", guid) != 1) die(2, "plan: no guid");

    size_t n_start = 0, k_in = 0, m_out = 0;
    char start_kind[MAX_START];
    unsigned start_vr[MAX_START], *in_vr, *out_vr;
    double start_v[MAX_START];
    char word[64];
    for (;;) {
        if (fscanf(plan, "%63s", word) != 1) die(2, "plan: ended before `inputs`");
        if (strcmp(word, "inputs") == 0) break;
        const char *kinds[] = {"real", "int", "enum", "bool"};
        int kind = -1;
        for (int j = 0; j < 4; j++)
            if (strcmp(word, kinds[j]) == 0) kind = j;
        if (kind < 0 || n_start >= MAX_START) die(2, "plan: unexpected `%s`", word);
        if (fscanf(plan, "%u %lf", &start_vr[n_start], &start_v[n_start]) != 2) die(2, "plan: bad %s start value", word);
        start_kind[n_start++] = "rieb"[kind];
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

    lib = LIB_OPEN(argv[2]);
    if (!lib) die(3, "cannot load %s", argv[2]);
    m->instantiate(guid);
    for (size_t i = 0; i < n_start; i++) m->set(start_kind[i], start_vr[i], start_v[i]);
    m->init(t0, tstop, in_vr, k_in, u);

    size_t rows = n / every + 1, width = m_out + 1;
    double *y = malloc(rows * width * sizeof *y), *replay = malloc(rows * width * sizeof *y);
    y[0] = t0;
    m->get_reals(out_vr, m_out, y + 1);
    size_t mid = (n / 2 / every) * every; /* a recorded step, so the replay starts on a row */
    char *blob = NULL;
    size_t blob_len = 0;
    for (size_t k = 0; k < n; k++) {
        if (k == mid) blob_len = m->save(&blob);
        m->set_reals(in_vr, k_in, u + k * k_in);
        m->step(t0 + (double)k * h, h);
        if ((k + 1) % every == 0) {
            double *row = y + ((k + 1) / every) * width;
            row[0] = t0 + (double)(k + 1) * h;
            m->get_reals(out_vr, m_out, row + 1);
        }
    }

    /* Replay the second half from the serialized state. */
    m->restore(blob, blob_len);
    for (size_t k = mid; k < n; k++) {
        m->set_reals(in_vr, k_in, u + k * k_in);
        m->step(t0 + (double)k * h, h);
        if ((k + 1) % every == 0) {
            double *row = replay + ((k + 1) / every) * width;
            row[0] = t0 + (double)(k + 1) * h;
            m->get_reals(out_vr, m_out, row + 1);
        }
    }
    size_t first = mid / every + 1;
    if (memcmp(y + first * width, replay + first * width, (rows - first) * width * sizeof *y) != 0)
        die(4, "the replay from the serialized state at t = %.17g differs from the first run", t0 + (double)mid * h);
    m->finish();
    LIB_CLOSE(lib);

    FILE *out = fopen(argv[4], "w");
    if (!out) die(2, "cannot write %s", argv[4]);
    for (size_t r = 0; r < rows; r++) {
        for (size_t j = 0; j < width; j++) fprintf(out, j ? " %.17g" : "%.17g", y[r * width + j]);
        fputc('\n', out);
    }
    fclose(out);
    fprintf(stderr,
            "fmi_master: FMI %s.0, %zu steps, %zu rows; replay of %zu rows from a %zu-byte serialized state: identical\n",
            argv[1], n, rows, rows - first, blob_len);
    free(blob);
    free(y);
    free(replay);
    free(u);
    free(in_vr);
    free(out_vr);
    return 0;
}
