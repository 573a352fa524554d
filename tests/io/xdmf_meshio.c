/* xdmf_meshio.c - writes a synthetic record (synth.h, 9 steps) and has
 * xdmf_meshio.py open its XDMF 3 sidecar with meshio; exits with the
 * script's status (77 = skipped when /usr/bin/python3, meshio or h5py is
 * missing). Debian's python3, not the first python3 on PATH, which may lack
 * Debian's packages. Usage: xdmf_meshio SCRIPT WORKDIR */
#include "synth.h"

#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: xdmf_meshio SCRIPT WORKDIR\n");
        return 2;
    }
    const char *py = "/usr/bin/python3";
    if (access(py, X_OK) != 0) {
        printf("xdmf_meshio: skipped, %s is not installed\n", py);
        return 77;
    }
    mkdir(argv[2], 0755);
    char rec[1024], xdmf[1040];
    snprintf(rec, sizeof rec, "%s/meshio.h5", argv[2]);
    snprintf(xdmf, sizeof xdmf, "%s/meshio.xdmf", argv[2]);
    unlink(rec);
    bct_error err = { 0 };
    if (syn_write(rec, 9, &err) != 0) {
        fprintf(stderr, "xdmf_meshio: %s\n", err.msg);
        return 1;
    }
    fflush(stdout);
    execl(py, py, argv[1], xdmf, rec, (char *)NULL);
    perror(py);
    return 1;
}
