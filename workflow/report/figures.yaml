# The report's figures, each declared once; the figure rules, REPORT.md, the published copy and the
# pipeline's test all read this list (analysis/figures.py loads and checks it). A figure:
#   title:   what it shows, in a line (its alt text and caption's head in REPORT.md and REPORT.html)
#   script:  its script (workflow/scripts/<name>.py: the `snakemake` object, writes output.png and .pdf)
#   caption: its caption (reStructuredText, a Jinja template with the config, as Snakemake's report renders it)
#   reads:   what it plots, by name: snapshot (the first snapshot run's file) or a table of tables/
#            (runs, profiles, sets, profiles_sets, ...: workflow/rules/figures.smk FIGURE_SOURCES)
#   modules: (optional) the analysis/ modules its script draws with, beyond analysis/plotstyle.py
#   paper:   what the paper's own figure shows, next to ours in REPORT.md ("**The paper:** ..."), or
#            null for a figure the paper does not have. Our fig1..fig5 are the paper's Figs. 1-5
#            (reproduction-notes.md, "Figures to assemble"). An entry has
#     shows:   the paper's figure and the trend its text states, in words; quotes in "..." are verbatim
#     numbers: every number the paper's text or captions give for the figure, each with
#              quantity, value (as the paper gives it: no number here that its quote lacks) and
#              where (section / figure and a verbatim "quote" of the sentence that gives it);
#              an empty list: the paper gives no numbers for this figure
#     claims:  the claims of reproduction-notes.md (analysis/claims.py STATEMENTS) the figure bears on
# tests/python/test_paper_figures.py checks that every "quote" occurs in the paper's text and that every
# number of a value occurs in its quote. Nothing here is read off the paper's plots: its text gives no
# values of Q, v_y, phi, v_c or phi_c, only the trends and the placements below.

fig1:
  title: Front view of the flowing silo, grains coloured by speed
  script: workflow/scripts/fig1.py
  caption: workflow/report/fig1.rst
  reads: [snapshot]
  modules: [analysis/front_view.py]
  paper:
    shows: >-
      A front view of the quasi-two-dimensional silo during the flow, the cylindrical obstacle centred
      above the aperture in the base: "The coordinate axes and geometrical parameters are suitably
      indicated." The text refers to it for the placement h_o and for "the front and rear walls, along the
      z direction (see Fig. 1)". The caption names no colouring and gives no grain speeds; our Fig. 1
      colours the grains by speed.
    numbers:
      - quantity: aperture width D and obstacle diameter d_o
        value: D = d_o = 10 d
        where: '§2 (Methodology): "The aperture (D) and obstacle (d_o) sizes are equal and fixed at $D=d_o=10d$."'
      - quantity: obstacle placement h_o, measured from the outlet
        value: 5 d to 25 d
        where: '§2: "The vertical placement h_o of the obstacle, measured from the outlet, is varied between $5d$ and $25d$; see Fig. 1."'
      - quantity: size of the obstacle's surface grains (bumps)
        value: 0.3 d
        where: '§2: "The obstacle has a bumpy surface and comprises grains of size $0.3d$."'
      - quantity: silo thickness t and width W
        value: t = 1.2 d, W = 50 d
        where: '§2: "The thickness and width of the silo are $t = 1.2d$ and $W = 50d$, respectively."'
      - quantity: initial fill height H
        value: H ≈ 350 d
        where: '§2: "The initial fill height of grains is $H \approx 350d$."'
      - quantity: where grains leave and re-enter from the top (the paper writes this level as h_o)
        value: 7 d below the outlet
        where: '§2: "grains crossing the vertical location $h_o = 7d$ below the outlet re-enter the system from the top with the same velocity"'
      - quantity: grain size polydispersity about the mean diameter d
        value: ± 10 %
        where: '§2: "having a size polydispersity of $\pm 10\%$ with mean diameter d"'
    claims: []

fig2:
  title: Flow rate Q and Q/Q_n against the obstacle's height h_o
  script: workflow/scripts/fig2.py
  caption: workflow/report/fig2.rst
  reads: [runs]
  paper:
    shows: >-
      (a) The mass flow rate Q against the obstacle placement h_o, smooth and rough front/rear walls, each
      against its no-obstacle flow rate; (b) Q/Q_n against h_o. With rough walls Q is lower ("due to
      increased dissipation"); for both systems Q grows as the obstacle moves away from the exit. With rough
      walls it levels off at a nearly constant value, the no-obstacle one; with smooth walls it does not
      reach Q_n at any placement studied and stays nearly 10 % below it at the highest one. In (b), at the
      closest placement the obstacle reduces Q less with rough walls, and Q/Q_n rises to 1 faster with h_o
      for rough walls. The text gives no value of Q or Q/Q_n itself.
    numbers:
      - quantity: shortfall of Q below Q_n, smooth walls, at the highest placement
        value: nearly 10 %
        where: '§3.1, on Fig. 2(a): "The flow rate decreases by nearly 10% for the highest obstacle location for the smooth-wall system."'
      - quantity: the placements of the curves (the highest is 25 d)
        value: h_o = 5 d to 25 d
        where: '§2: "is varied between $5d$ and $25d$"; §3.1: "for the vertical placements considered here"'
      - quantity: closest placement, where the reduction of Q is smaller for rough walls
        value: h_o = 5 d
        where: '§3.1, on Fig. 2(b): "For the closest placement of the obstacle ($h_o = 5d$), it is interesting to note that the reduction in the flow rate by placing an obstacle is less for rough walls."'
    claims: [1, 2, 3, 4]

fig3:
  title: Exit velocity profiles v_y(x) across the aperture
  script: workflow/scripts/fig3.py
  caption: workflow/report/fig3.rst
  reads: [profiles]
  paper:
    shows: >-
      The vertical velocity v_y across the exit against x/R, (a) smooth and (b) rough walls, one profile
      per obstacle placement and the no-obstacle one. The profiles are symmetric about the outlet centre
      and the grains descend faster with smooth walls. With rough walls the profiles coincide with the
      no-obstacle profile once the obstacle is above "a threshold height" (the paper does not give its
      value); with smooth walls they do not.
    numbers:
      - quantity: scale of the x axis
        value: R = D/2 (D = 10 d)
        where: 'Fig. 3 caption: "where $R = D/2$"; §2: "fixed at $D=d_o=10d$"'
    claims: [5]

fig4:
  title: Exit solid-fraction profiles phi(x) across the aperture
  script: workflow/scripts/fig4.py
  caption: workflow/report/fig4.rst
  reads: [profiles]
  paper:
    shows: >-
      The solid fraction across the exit against x/R, (a) smooth and (b) rough walls, one profile per
      placement and the no-obstacle one. Unlike the velocity, the solid fraction at the aperture is the
      same as without obstacle for the higher placements (h_o > 10 d), for both systems; and it is higher
      with smooth walls than with rough ones at every placement, in line with the denser packing of
      frictionless than of frictional spheres (the paper's ref. 14). The text gives no value of the solid
      fraction.
    numbers:
      - quantity: placements above which the solid-fraction profile equals the no-obstacle one (both systems)
        value: h_o > 10 d
        where: '§3.2, on Fig. 4: "the density of grains passing through the aperture does not change for higher obstacle placements ($h_o > 10d$) for both the smooth and rough walls"'
      - quantity: scale of the x axis
        value: R = D/2
        where: 'Fig. 4 caption: "Here, $R = D/2$."'
    claims: [6]

fig5:
  title: Central exit velocity and solid fraction against h_o, as ratios to no obstacle
  script: workflow/scripts/fig5.py
  caption: workflow/report/fig5.rst
  reads: [runs]
  paper:
    shows: >-
      (a) The central exit velocity v_c/v_cn and (b) the central solid fraction phi_c/phi_cn, each scaled
      by its no-obstacle value, against h_o for both systems. The velocity follows the trend of the flow
      rate, with the larger reduction for smooth walls ("cf. Fig. 2(b)"); the density changes less for
      smooth walls than for rough ones (the paper: "the change in density is less than the rough-wall
      case"); the velocity is the quantity the obstacle affects most, most of all with smooth walls.
    numbers: []
    claims: [7]
