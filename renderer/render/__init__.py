"""What a render is: its parameters, cost, camera, styles, tonal art maps, engine targets and
image composition (sheets, animations). No GL here: ``renderer.gl`` draws what this declares."""
