// Keeps cwm_integrators a valid library while every part of it is header-only.
