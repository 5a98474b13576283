/*
 * Unit tests of the native layer's pure C helpers (fmus/native/common/wavecat_util.c): URI decoding, the
 * UTF-8 check, '%' escaping and the serialized state's header. Compiled with the helpers (under the
 * sanitizers by tests/native/test_native_hostile.py) and run; prints one line per failed check and
 * "checks N failed M", exit status 1 if any failed.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/wavecat_util.h"

static int checks, failed;

#define EXPECT(cond, ...)                                                                             \
    do {                                                                                              \
        ++checks;                                                                                     \
        if (!(cond)) {                                                                                \
            ++failed;                                                                                 \
            printf("FAIL line %d: ", __LINE__);                                                       \
            printf(__VA_ARGS__);                                                                      \
            printf("\n");                                                                             \
        }                                                                                             \
    } while (0)

static void uri_ok(const char *uri, const char *path) {
    char out[64];
    const char *why = NULL;
    int ok = wc_uri_to_path(uri, out, sizeof out, &why);
    EXPECT(ok && strcmp(out, path) == 0, "%s -> %s (expected %s; %s)", uri, ok ? out : "refused", path, why ? why : "");
}

static void uri_refused(const char *uri, const char *reason_part) {
    char out[64];
    const char *why = NULL;
    int ok = wc_uri_to_path(uri, out, sizeof out, &why);
    EXPECT(!ok && why && strstr(why, reason_part), "%s must be refused for '%s' (got %s)", uri ? uri : "(null)",
           reason_part, ok ? out : why);
}

static void test_uri(void) {
    uri_ok("file:///a/b", "/a/b");
    uri_ok("file://localhost/a/b/", "/a/b");
    uri_ok("FILE://LocalHost/a", "/a");
    uri_ok("file:/a%20b/c", "/a b/c");
    uri_ok("file:///d%C3%A9%25", "/d\xc3\xa9%");
    uri_ok("file:///", "/");
    uri_refused(NULL, "NULL");
    uri_refused("http://x/a", "not a file URI");
    uri_refused("file://server/a", "neither empty nor localhost");
    uri_refused("file:a/b", "not absolute");
    uri_refused("file:///a?b", "query or fragment");
    uri_refused("file:///a#b", "query or fragment");
    uri_refused("file:///a%2", "two hexadecimal digits");
    uri_refused("file:///a%zz", "two hexadecimal digits");
    uri_refused("file:///a%00b", "NUL");
    uri_refused("file:///a\tb", "control character");
    uri_refused("file:///aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa", "longer");
}

static void test_utf8(void) {
    struct {
        const char *s;
        long bad;
    } cases[] = {
        {"", -1},          {"plain", -1},        {"d\xc3\xa9", -1},         {"\xe2\x82\xac", -1},
        {"\xf0\x9f\x8c\x8a", -1}, {"\xff", 0},   {"a\xc0\xaf", 1},          {"ab\xed\xa0\x80", 2},
        {"\xf4\x90\x80\x80", 0},  {"\xc3", 0},   {"x\xe2\x82", 1},          {"\x80", 0},
        {"\xe0\x80\x80", 0},      {"\xf0\x80\x80\x80", 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        long got = wc_utf8_error((const unsigned char *)cases[i].s);
        EXPECT(got == cases[i].bad, "utf8 case %zu: %ld, expected %ld", i, got, cases[i].bad);
    }
}

static void test_escape(void) {
    const char *in[] = {"", "no percent", "%", "100 %d %s %%", "%%%"};
    const char *out[] = {"", "no percent", "%%", "100 %%d %%s %%%%", "%%%%%%"};
    for (size_t i = 0; i < 5; ++i) {
        char *e = wc_escape_percent(in[i]);
        EXPECT(e && strcmp(e, out[i]) == 0, "escape '%s' -> '%s'", in[i], e ? e : "(null)");
        char printed[64];
        snprintf(printed, sizeof printed, e, 0); /* the escaped text prints as the text itself */
        EXPECT(strcmp(printed, in[i]) == 0, "escaped '%s' printed as '%s'", in[i], printed);
        free(e);
    }
}

static void test_crc32(void) {
    /* the check value of CRC-32/ISO-HDLC, and continuing over pieces is the whole's */
    EXPECT(wc_crc32(0, (const unsigned char *)"123456789", 9) == 0xCBF43926u, "crc32 check value");
    uint32_t part = wc_crc32(0, (const unsigned char *)"1234", 4);
    EXPECT(wc_crc32(part, (const unsigned char *)"56789", 5) == 0xCBF43926u, "crc32 in two pieces");
    EXPECT(wc_crc32(0, (const unsigned char *)"", 0) == 0u, "crc32 of nothing");
}

static void test_header(void) {
    const char *guid = "{0f4e7e1c-0000-4000-8000-000000000001}";
    WcStateHeader h = {4, 1, 1, 0, 12.5, 60.0}, back;
    const char payload[] = "slave bytes";
    size_t head = wc_header_size(guid), n = sizeof payload, offset = 0;
    EXPECT(head == 8 + 4 + 4 + strlen(guid) + 16 + 16 + 8 + 4, "header size %zu", head);
    unsigned char *buf = malloc(head + n);
    wc_header_write(buf, guid, &h, payload, n);
    EXPECT(memcmp(buf + head, payload, n) == 0, "the payload follows the header");
    char why[256];
    const char *err = wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why);
    EXPECT(!err, "a state reads back (%s)", err ? err : "");
    EXPECT(!err && offset == head && memcmp(&back, &h, sizeof h) == 0, "header fields round-trip");
    /* another FMU's GUID */
    err = wc_header_read(buf, head + n, "{another}", &back, &offset, why, sizeof why);
    EXPECT(err && strstr(err, "another FMU") && strstr(err, guid), "another GUID refused (%s)", err ? err : "accepted");
    /* another format version */
    unsigned char saved = buf[8];
    buf[8] = 4;
    err = wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why);
    EXPECT(err && strstr(err, "format 4"), "format 4 refused (%s)", err ? err : "accepted");
    buf[8] = saved;
    /* every byte changed, one at a time, in every bit: refused (the CRC-32 covers every byte but its own, and a
       change of those is a mismatch too) */
    size_t accepted = 0;
    for (size_t i = 0; i < head + n; ++i) {
        for (int bit = 0; bit < 8; ++bit) {
            buf[i] ^= (unsigned char)(1u << bit);
            if (!wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why)) ++accepted;
            buf[i] ^= (unsigned char)(1u << bit);
        }
        unsigned char keep = buf[i];
        buf[i] = (unsigned char)~keep;
        if (!wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why)) ++accepted;
        buf[i] = keep;
    }
    EXPECT(accepted == 0, "%zu single-byte changes accepted", accepted);
    EXPECT(!wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why), "the state reads back again");
    /* a damaged GUID is named in printable ASCII (a host's logger decodes the message as text) */
    buf[16] = 0xFF;
    err = wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why);
    int printable = err != NULL;
    for (const char *q = err ? err : ""; *q; ++q) printable &= (unsigned char)*q >= 0x20 && (unsigned char)*q < 0x7F;
    EXPECT(printable && strstr(err, "\\xff"), "a damaged GUID shown as ASCII (%s)", err ? err : "accepted");
    buf[16] = (unsigned char)guid[0];
    /* a changed payload byte names the checksum */
    buf[head] ^= 1;
    err = wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why);
    EXPECT(err && strstr(err, "CRC-32"), "a changed payload refused by its CRC (%s)", err ? err : "accepted");
    buf[head] ^= 1;
    /* the first format's magic ("WCFMUST1") */
    buf[7] = '1';
    err = wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why);
    EXPECT(err && strstr(err, "format 1"), "format 1 refused (%s)", err ? err : "accepted");
    buf[7] = '\0';
    /* every truncation, and one byte too many */
    for (size_t size = 0; size < head + n; ++size)
        EXPECT(wc_header_read(buf, size, guid, &back, &offset, why, sizeof why) != NULL, "%zu bytes accepted", size);
    unsigned char *longer = malloc(head + n + 1);
    memcpy(longer, buf, head + n);
    longer[head + n] = 0;
    EXPECT(wc_header_read(longer, head + n + 1, guid, &back, &offset, why, sizeof why) != NULL, "a byte too many");
    free(longer);
    /* a GUID length beyond the buffer */
    unsigned char glen[4] = {0xff, 0xff, 0xff, 0x7f};
    memcpy(buf + 12, glen, 4);
    EXPECT(wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why) != NULL, "huge GUID length");
    uint32_t real_len = (uint32_t)strlen(guid);
    memcpy(buf + 12, &real_len, 4);
    /* a non-finite time */
    double nan_time = NAN;
    memcpy(buf + 16 + strlen(guid) + 16, &nan_time, 8);
    EXPECT(wc_header_read(buf, head + n, guid, &back, &offset, why, sizeof why) != NULL, "NaN time accepted");
    free(buf);
    /* not a state at all */
    EXPECT(wc_header_read((const unsigned char *)"0123456789abcdefgh", 18, guid, &back, &offset, why, sizeof why),
           "random bytes accepted");
}

/* the live sets: from four threads at once, each adds, finds and removes its own handles, and finds none of
   another's once removed; a handle never added, NULL and a removed one are never found */
static WcLive shared = WC_LIVE_INIT;

static void *live_worker(void *arg) {
    char *base = (char *)arg;
    long bad = 0;
    for (int round = 0; round < 200; ++round) {
        for (int i = 0; i < 50; ++i) bad += !wc_live_add(&shared, base + i);
        for (int i = 0; i < 50; ++i) bad += !wc_live_has(&shared, base + i);
        for (int i = 0; i < 50; ++i) bad += !wc_live_remove(&shared, base + i);
        for (int i = 0; i < 50; ++i) bad += wc_live_has(&shared, base + i) + wc_live_remove(&shared, base + i);
    }
    return (void *)bad;
}

static void test_live(void) {
    WcLive set = WC_LIVE_INIT;
    static int a, b; /* (addresses only) */
    EXPECT(!wc_live_has(&set, &a) && !wc_live_has(&set, NULL), "an empty set holds nothing");
    EXPECT(wc_live_add(&set, &a) && wc_live_has(&set, &a) && !wc_live_has(&set, &b), "one handle");
    EXPECT(wc_live_remove(&set, &a) && !wc_live_remove(&set, &a) && !wc_live_has(&set, &a), "removed once");
    static char many[1000];
    for (int i = 0; i < 1000; ++i) wc_live_add(&set, many + i); /* grows past its first 16 */
    int all = 1;
    for (int i = 0; i < 1000; ++i) all &= wc_live_has(&set, many + i);
    EXPECT(all && set.n == 1000, "1000 handles held (%zu)", set.n);
    free((void *)set.items);
    static char blocks[4][64];
    pthread_t t[4];
    for (int k = 0; k < 4; ++k) pthread_create(&t[k], NULL, live_worker, blocks[k]);
    long bad = 0;
    for (int k = 0; k < 4; ++k) {
        void *r;
        pthread_join(t[k], &r);
        bad += (long)r;
    }
    EXPECT(bad == 0 && shared.n == 0, "four threads at once: %ld wrong answers, %zu left", bad, shared.n);
}

int main(void) {
    test_live();
    test_uri();
    test_utf8();
    test_escape();
    test_crc32();
    test_header();
    printf("checks %d failed %d\n", checks, failed);
    return failed ? 1 : 0;
}
