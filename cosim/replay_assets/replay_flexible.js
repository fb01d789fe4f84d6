// softsole replay: the flexible soles' deformed foam (cosim/replay_flexible.py packs it).
// Per sole: the surface vertices X (sole frame) moved by shape @ eta, eta interpolated
// linearly between frames (so is the displacement: it is linear in eta); the bottom face
// coloured by the compression of its nodes, the other faces a translucent foam.

// makeFlexibleSole(THREE, surf, grp, name): the two meshes of one sole in its frame group
function makeFlexibleSole(THREE, surf, grp, name) {
  const pos = new THREE.BufferAttribute(new Float32Array(surf.X), 3);
  pos.setUsage(THREE.DynamicDrawUsage);
  const col = new THREE.BufferAttribute(new Float32Array(surf.X.length).fill(0.5), 3);
  col.setUsage(THREE.DynamicDrawUsage);
  const gb = new THREE.BufferGeometry();
  gb.setAttribute('position', pos);
  gb.setAttribute('color', col);
  gb.setIndex(new THREE.BufferAttribute(new Uint32Array(surf.bottom), 1));
  // drawn in front of the ground it rests on (the loaded bottom is within micrometres of it)
  const bottom = new THREE.Mesh(gb, new THREE.MeshBasicMaterial({
    vertexColors: true, side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: -1, polygonOffsetUnits: -4,
  }));
  bottom.name = name + ':surface';
  bottom.frustumCulled = false;
  grp.add(bottom);
  const gf = new THREE.BufferGeometry();
  gf.setAttribute('position', pos);
  gf.setIndex(new THREE.BufferAttribute(new Uint32Array(surf.foam), 1));
  gf.computeVertexNormals();
  const foam = new THREE.Mesh(gf,
    new THREE.MeshLambertMaterial({ color: 0x3a3f47, transparent: true, opacity: 0.28, depthWrite: false }));
  foam.name = name + ':foam';
  foam.frustumCulled = false;
  grp.add(foam);
  return { pos, col, eta: new Float64Array(surf.NM) };
}

// deformFlexibleSole(surf, s, f, i, j, a, colourOf): sole f between frames i and j (weight a)
function deformFlexibleSole(surf, s, f, i, j, a, colourOf) {
  const NM = surf.NM, Q = surf.Q, SH = surf.SH, X = surf.X, q = s.eta;
  const oi = (i * 2 + f) * NM, oj = (j * 2 + f) * NM;
  for (let m = 0; m < NM; m++) q[m] = Q[oi + m] * (1 - a) + Q[oj + m] * a;
  const P = s.pos.array;
  for (let r = 0; r < X.length; r++) {
    let acc = X[r];
    const o = r * NM;
    for (let m = 0; m < NM; m++) acc += SH[o + m] * q[m];
    P[r] = acc;
  }
  const C = s.col.array, rgb = [0, 0, 0];
  for (let p = 0; p < surf.NB; p++) {
    colourOf(f, p, rgb);
    C[3 * p] = rgb[0]; C[3 * p + 1] = rgb[1]; C[3 * p + 2] = rgb[2];
  }
  s.pos.needsUpdate = true;
  s.col.needsUpdate = true;
}
