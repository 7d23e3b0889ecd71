"""Pictures of the flow, on top of the solver (which never imports this package).

- colormaps: sequential (speed) and diverging (vorticity) maps, plain NumPy;
- vorticity: the SPH vorticity of SPEC section 7;
- quantities: what the fluid is coloured by, units, automatic colour range;
- view, state: the fixed window onto the tank; one moment of a run;
- ggui, fallback, detect: the two particle renderers and the choice between them;
- frame: panels, labels and the colour bar (Pillow);
- video: frames and movie of `tisph run --render`;
- compare: runs side by side (`tisph compare`);
- doctor: what `tisph doctor` reports (archs, renderer, picture packages).

The command-line side (`run --render`, `tisph compare`, `tisph doctor`) is
tisph.cli.pictures.
"""
