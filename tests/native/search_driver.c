/* wc_find_runtime (fmus/native/loader/wavecat_search.c) from the command line, for tests/native/test_runtime_search.py:
 *   search_driver VERSION LIBRARY MODULES   (the environment says where to look)
 * prints "found LABEL|HOME|LIBRARY|PATH" or "none", then "tried NOTES". */
#include <stdio.h>

#include "loader/wavecat_search.h"

int main(int argc, char **argv) {
    if (argc != 4) return 2;
    static WcRuntime rt;
    char tried[4000] = "";
    if (wc_find_runtime(argv[1], argv[2], argv[3], &rt, tried, sizeof tried))
        printf("found %s|%s|%s|%s\n", rt.label, rt.home, rt.library, rt.path);
    else
        printf("none\n");
    printf("tried %s\n", tried);
    return 0;
}
