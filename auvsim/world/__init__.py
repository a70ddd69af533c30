"""The truth world, which the vehicle never sees directly: the seeded vortices and obstacles
with their process noise (``truth``), the composable current parts (background, tide, gridded
forecast) of the true field (``current_parts``) and the shipped charts (``charts``)."""
