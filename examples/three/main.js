// A three.js scene of an app's kind: OrbitControls, a ground plane, a sun and a sky light, a lit
// box, and a machtex export (scene.glb beside this page, or ?src=URL) played through the
// machtex-web plugin: the façade's texture is blended again for every view the orbit reaches.
import * as THREE from 'three';
import {GLTFLoader} from 'three/addons/loaders/GLTFLoader.js';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';
import {MachtexViewDependentPlugin} from 'machtex-web/three';

const $ = (id) => document.getElementById(id);
const src = new URLSearchParams(location.search).get('src') || 'scene.glb';

const renderer = new THREE.WebGLRenderer({antialias: true});
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.shadowMap.enabled = true;
document.body.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x9fb8cf);
scene.add(new THREE.HemisphereLight(0xdfeeff, 0x4a4035, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.5);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(45, window.innerWidth / window.innerHeight, 0.01, 500);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enableDamping = true;

async function main() {
  // The plugin: one line on the loader; the façade's mesh gets the view-dependent material.
  const loader = new GLTFLoader();
  loader.register((parser) => new MachtexViewDependentPlugin(parser, {renderer}));
  const gltf = await loader.loadAsync(src);
  const machtex = gltf.parser.plugins.MACHTEX_view_dependent;
  if (machtex.error) $('message').textContent = machtex.error;  // the fallback texture shows
  scene.add(gltf.scene);

  // Stand the asset on the ground and frame it from the side its photographs were taken.
  gltf.scene.updateMatrixWorld(true);
  const box = new THREE.Box3().setFromObject(gltf.scene);
  const size = box.getSize(new THREE.Vector3()), centre = box.getCenter(new THREE.Vector3());
  const span = Math.max(size.x, size.y, size.z);
  gltf.scene.position.y -= box.min.y;
  centre.y -= box.min.y;
  const ground = new THREE.Mesh(new THREE.CircleGeometry(4 * span, 64), new THREE.MeshStandardMaterial({color: 0x6f7b5a, roughness: 0.95}));
  ground.rotation.x = -Math.PI / 2;
  ground.position.y = -1e-3 * span;
  ground.receiveShadow = true;
  scene.add(ground);
  const block = new THREE.Mesh(new THREE.BoxGeometry(0.15 * span, 0.15 * span, 0.15 * span), new THREE.MeshStandardMaterial({color: 0xb0643c}));
  block.position.set(centre.x + 0.7 * span, 0.075 * span, centre.z + 0.4 * span);
  block.castShadow = true;
  scene.add(block);
  sun.position.set(centre.x + span, 2 * span, centre.z + 1.5 * span);
  sun.castShadow = true;
  const front = new THREE.Vector3();
  if (machtex.ready) {
    // The mean capture camera, in the scene: where the photographs look from.
    machtex.meshes[0].updateWorldMatrix(true, false);
    for (const c of machtex.data.cameras) front.add(new THREE.Vector3(...c.center).applyMatrix4(machtex.meshes[0].matrixWorld));
    front.divideScalar(machtex.data.cameras.length).sub(centre).setY(0);
  }
  if (front.lengthSq() === 0) front.set(0, 0, 1);
  camera.position.copy(centre).addScaledVector(front.normalize(), 1.6 * span).add(new THREE.Vector3(0, 0.25 * span, 0));
  controls.target.copy(centre);
  controls.update();

  // The plugin's properties, from the panel.
  $('mode').value = machtex.mode;
  $('k').value = machtex.k;
  $('width').value = machtex.fdiWidth;
  $('relief').checked = machtex.relief;
  $('relief').disabled = !machtex.hasRelief;
  $('mode').addEventListener('input', (e) => { machtex.mode = e.target.value; });
  $('k').addEventListener('input', (e) => { machtex.k = Math.min(8, Math.max(1, parseInt(e.target.value, 10) || 1)); });
  $('width').addEventListener('input', (e) => { machtex.fdiWidth = Number(e.target.value); });
  $('relief').addEventListener('input', (e) => { machtex.relief = e.target.checked; });

  return machtex;
}

window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});

const machtex = await main().catch((e) => {
  $('message').textContent = `${src}: ${e.message || e}`;
  document.documentElement.dataset.frame = `error: ${e.message || e}`;
  throw e;
});
renderer.setAnimationLoop(() => {
  controls.update();
  renderer.render(scene, camera);
  const s = machtex.stats;
  $('stats').textContent = machtex.ready ? `${s.views} views blended, last ${s.lastMs.toFixed(1)} ms` : 'fallback texture';
  document.documentElement.dataset.frame ||= 'ready';  // for tests: the first frame is drawn
});
window.example = {renderer, scene, camera, controls, machtex};
