/* The libcurl calls of CFITSIO's network drivers (https://, ftps:// file names), for the starcal
 * program linked with CFITSIO's static archive (cmake/static_program.cmake). starcal opens only
 * local files (fits_open_diskfile), so these are never reached but through CFITSIO's own
 * start-up (curl_global_init, which succeeds here) and its exit (curl_global_cleanup); a
 * transfer fails (CURLE_FAILED_INIT) instead of loading libcurl-gnutls and its 30 libraries. */
#include <stddef.h>

enum { kCurlOk = 0, kCurlFailedInit = 2 };

int curl_global_init(long flags) {
  (void)flags;
  return kCurlOk;
}
void curl_global_cleanup(void) {}
void* curl_easy_init(void) { return NULL; } /* no handle: CFITSIO reports the open as failed */
int curl_easy_setopt(void* handle, int option, ...) {
  (void)handle;
  (void)option;
  return kCurlFailedInit;
}
int curl_easy_perform(void* handle) {
  (void)handle;
  return kCurlFailedInit;
}
void curl_easy_cleanup(void* handle) { (void)handle; }
