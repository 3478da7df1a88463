// Compiled into every executable of an AddressSanitizer build (GLOCAL_SANITIZE=address,...).
//
// Fast DDS 2.9.1 deletes its StatisticsWriterImpl through a base pointer of another size when a
// DataWriter is destroyed (inside libfastrtps, not our code); AddressSanitizer would abort every
// process at its first writer deletion. Everything else stays checked.
extern "C" const char* __asan_default_options() { return "new_delete_type_mismatch=0"; }
