/* Preloaded into the Xvfb UI tests in AddressSanitizer builds only: keeps shared libraries
 * mapped at exit, so LeakSanitizer can name the system libraries (D-Bus, Mesa) whose one-time
 * allocations tests/lsan_gl.supp suppresses, instead of reporting "<unknown module>". */
int dlclose(void* handle)
{
    (void)handle;
    return 0;
}
