// drumvib: front-loading washing-machine cabinet, sheet-steel shell model.
//
// Units: METRES (SI).  Frame: X = drum axis (front-back, FRONT at +X),
// Y up (floor at y = 0), Z lateral.  Origin at the floor centre of the
// footprint.  "left" = -Z side, "right" = +Z side: the machine's own left
// and right when it faces +X (a person standing in front of the door sees
// "left" on their right hand).
//
// Mesh: all-quad, structured.  Every panel is cut into rectangles on a
// common set of break lines (Xs, Ys, Zs below) so that each piece is a
// 4-sided transfinite patch; the door opening sits in an O-grid of eight
// patches (split every 45 deg).  Beads (stiffening ribs, inward,
// depth dr) stand on break lines of the side walls, top, back and front.
// Pieces are glued with BooleanFragments (conforming: shared
// curves and nodes at every joint).  Every interface point is a corner of
// some pieces, hence a real mesh node.
//
// Parameter: h = target element edge length [m] (set with -setnumber h V
// or gmsh.parser.setNumber("h", [V]) before opening).  make_meshes.py uses
// h = 0.045 (~2k quads), 0.0088 (~37k), 0.0045 (~150k).
//
// Physical groups
//   surfaces : front, back, left, right, top, base_frame, base_cross,
//              door_ring, rear_flange, top_frame (40 mm perimeter of the
//              top), beads (all stiffening ribs)
//   curves   : bottom_edge (outer bottom edges of the four walls, y = 0)
//   points   : feet (4 bottom corners), spring_top_left, spring_top_right,
//              damper_bottom_left, damper_bottom_right (one node each)

SetFactory("OpenCASCADE");
If (!Exists(h))
  h = 0.045;   // default: the ~2k-quad mesh
EndIf

W  = 0.595;      // width  (Z)
H  = 0.85;       // height (Y)
D  = 0.57;       // depth  (X)
xf = D/2;        // front plane
xb = -D/2;       // back plane
zl = -W/2;       // left wall  (-Z)
zr =  W/2;       // right wall (+Z)
bf = 0.04;       // base frame / top frame: perimeter flange width
c  = 0.03;       // half width (X) of the base cross member (damper seat)
zd = 0.2;        // damper points at z = +-zd on the cross member
yc = 0.48;       // door centre height
rd = 0.16;       // door opening radius (diameter 320 mm)
td = 0.03;       // door ring (collar) depth, pointing inward (-X)
a  = W/2 - bf;   // half size of the square around the door (O-grid)
y1 = 0.04;       // rear flange: bottom end
ys = 0.81;       // spring attachment height = top end of the rear flange
g  = 0.03;       // rear flange width (folded at 45 deg into the cabinet)
gd = g/Sqrt(2);
dr = gd;         // bead (stiffening rib) depth, inward: 21.2 mm
xr = 0.14;       // side/top bead frames at x = -xr, 0, +xr

Xs[] = {xb, xb+dr, xb+bf, -xr, -c, 0, c, xr, xf-bf, xf-dr, xf};
Ys[] = {0, y1, yc-a, yc, yc+a, ys, H-dr, H};
Zs[] = {zl, zl+dr, -a, 0, a, zr-dr, zr};
XR[] = {-xr, 0, xr};        // bead frames (side legs + top cross bead)
YB[] = {yc-a, yc, yc+a};    // horizontal back beads
YF[] = {yc-a, yc+a};        // horizontal front beads (door frame)
ZF[] = {-a, a};             // vertical front beads (door frame)
hc = 0.03;       // height of the cross member's channel webs

// ---------------------------------------------------------------- helper
// Quad: plane surface through the 4 corners P[0..3] (given in order).
Macro Quad
  For qi In {0:3}
    qp[qi] = newp; Point(qp[qi]) = {P[3*qi], P[3*qi+1], P[3*qi+2]};
  EndFor
  For qi In {0:3}
    ql[qi] = newc; Line(ql[qi]) = {qp[qi], qp[(qi+1)%4]};
  EndFor
  qll = newcl; Curve Loop(qll) = {ql[0], ql[1], ql[2], ql[3]};
  qs = news; Plane Surface(qs) = {qll};
Return

// ---------------------------------------------------------------- walls
// side walls (z = zl, zr): Xs x Ys
For k In {0:1}
  zw = (k == 0) ? zl : zr;
  For i In {0:#Xs[]-2}
    For j In {0:#Ys[]-2}
      P[] = {Xs[i],Ys[j],zw, Xs[i+1],Ys[j],zw, Xs[i+1],Ys[j+1],zw, Xs[i],Ys[j+1],zw};
      Call Quad;
    EndFor
  EndFor
EndFor
// back (x = xb): Zs x Ys
For i In {0:#Zs[]-2}
  For j In {0:#Ys[]-2}
    P[] = {xb,Ys[j],Zs[i], xb,Ys[j],Zs[i+1], xb,Ys[j+1],Zs[i+1], xb,Ys[j+1],Zs[i]};
    Call Quad;
  EndFor
EndFor
// front (x = xf): Zs x Ys without the door square |z| < a, |y - yc| < a
For i In {0:#Zs[]-2}
  For j In {0:#Ys[]-2}
    If (!(Zs[i] >= -a-1e-9 && Zs[i+1] <= a+1e-9 && Ys[j] >= yc-a-1e-9 && Ys[j+1] <= yc+a+1e-9))
      P[] = {xf,Ys[j],Zs[i], xf,Ys[j],Zs[i+1], xf,Ys[j+1],Zs[i+1], xf,Ys[j+1],Zs[i]};
      Call Quad;
    EndIf
  EndFor
EndFor
// top (y = H): Xs x Zs (the perimeter cells are the top frame)
For i In {0:#Xs[]-2}
  For k In {0:#Zs[]-2}
    P[] = {Xs[i],H,Zs[k], Xs[i+1],H,Zs[k], Xs[i+1],H,Zs[k+1], Xs[i],H,Zs[k+1]};
    Call Quad;
  EndFor
EndFor
// base frame (y = 0): the cells of Xs x Zs outside the inner rectangle
For i In {0:#Xs[]-2}
  For k In {0:#Zs[]-2}
    If (Xs[i+1] <= xb+bf+1e-9 || Xs[i] >= xf-bf-1e-9 || Zs[k+1] <= -a+1e-9 || Zs[k] >= a-1e-9)
      P[] = {Xs[i],0,Zs[k], Xs[i+1],0,Zs[k], Xs[i+1],0,Zs[k+1], Xs[i],0,Zs[k+1]};
      Call Quad;
    EndIf
  EndFor
EndFor
// base cross member (y = 0): x in [-c, c], z in [-a, a], cut at x = 0, z = +-zd
Xc[] = {-c, 0, c};
Zc[] = {-a, -zd, zd, a};
For i In {0:1}
  For k In {0:2}
    P[] = {Xc[i],0,Zc[k], Xc[i+1],0,Zc[k], Xc[i+1],0,Zc[k+1], Xc[i],0,Zc[k+1]};
    Call Quad;
  EndFor
EndFor
// its channel webs: vertical strips along the long edges x = +-c, height hc
For i In {0:1}
  For k In {0:2}
    P[] = {Xc[2*i],0,Zc[k], Xc[2*i],0,Zc[k+1], Xc[2*i],hc,Zc[k+1], Xc[2*i],hc,Zc[k]};
    Call Quad;
  EndFor
EndFor
// rear flanges: 45 deg folded strips on the rear vertical edges, y in [y1, ys]
For k In {0:1}
  zw = (k == 0) ? zl : zr;
  dz = (k == 0) ? gd : -gd;
  For j In {1:#Ys[]-4}
    P[] = {xb,Ys[j],zw, xb+gd,Ys[j],zw+dz, xb+gd,Ys[j+1],zw+dz, xb,Ys[j+1],zw};
    Call Quad;
  EndFor
EndFor

// ---------------------------------------------------------------- beads
// Swaged beads, modelled as inward ribs of depth dr on the break lines.
// Bead frames in the planes x = XR[]: a leg on each side wall
// (z within dr of the wall, full height) joined by a cross bead under the
// top (y in [H-dr, H]).
For r In {0:#XR[]-1}
  For i In {0:#Zs[]-2}
    For j In {0:#Ys[]-2}
      If (Zs[i+1] <= zl+dr+1e-9 || Zs[i] >= zr-dr-1e-9 || Ys[j] >= H-dr-1e-9)
        P[] = {XR[r],Ys[j],Zs[i], XR[r],Ys[j],Zs[i+1], XR[r],Ys[j+1],Zs[i+1], XR[r],Ys[j+1],Zs[i]};
        Call Quad;
      EndIf
    EndFor
  EndFor
EndFor
// back: a vertical bead at z = 0 (full height) and horizontal beads at
// y = YB[] from rear flange to rear flange (z in [zl+dr, zr-dr]).
For j In {0:#Ys[]-2}
  P[] = {xb,Ys[j],0, xb+dr,Ys[j],0, xb+dr,Ys[j+1],0, xb,Ys[j+1],0};
  Call Quad;
EndFor
For r In {0:#YB[]-1}
  For i In {1:#Zs[]-3}
    P[] = {xb,YB[r],Zs[i], xb+dr,YB[r],Zs[i], xb+dr,YB[r],Zs[i+1], xb,YB[r],Zs[i+1]};
    Call Quad;
  EndFor
EndFor

// front: beads framing the door square, vertical at z = ZF[] (full height)
// and horizontal at y = YF[] (full width)
For r In {0:#ZF[]-1}
  For j In {0:#Ys[]-2}
    P[] = {xf,Ys[j],ZF[r], xf-dr,Ys[j],ZF[r], xf-dr,Ys[j+1],ZF[r], xf,Ys[j+1],ZF[r]};
    Call Quad;
  EndFor
EndFor
For r In {0:#YF[]-1}
  For i In {0:#Zs[]-2}
    P[] = {xf,YF[r],Zs[i], xf-dr,YF[r],Zs[i], xf-dr,YF[r],Zs[i+1], xf,YF[r],Zs[i+1]};
    Call Quad;
  EndFor
EndFor

// ---------------------------------------------------------------- door
// O-grid: 8 patches between the square [-a,a]^2 (around (yc, 0)) and the
// circle of radius rd, split every 45 deg (at the square's corners and
// mid-sides); arcs extruded by -td for the ring.
pc = newp; Point(pc) = {xf, yc, 0};
For q In {0:7}
  t0 = q*Pi/4;
  t1 = t0 + Pi/4;
  // in the (z, y) plane: z = cos t, y = sin t; square point on the ray
  f0 = a/Max(Fabs(Cos(t0)), Fabs(Sin(t0)));
  f1 = a/Max(Fabs(Cos(t1)), Fabs(Sin(t1)));
  pa = newp; Point(pa) = {xf, yc + rd*Sin(t0), rd*Cos(t0)};
  pb = newp; Point(pb) = {xf, yc + rd*Sin(t1), rd*Cos(t1)};
  sa = newp; Point(sa) = {xf, yc + f0*Sin(t0), f0*Cos(t0)};
  sb = newp; Point(sb) = {xf, yc + f1*Sin(t1), f1*Cos(t1)};
  arc[q] = newc; Circle(arc[q]) = {pa, pc, pb};
  l1 = newc; Line(l1) = {pb, sb};
  l2 = newc; Line(l2) = {sb, sa};
  l3 = newc; Line(l3) = {sa, pa};
  cl = newcl; Curve Loop(cl) = {arc[q], l1, l2, l3};
  s = news; Plane Surface(s) = {cl};
EndFor
For q In {0:7}
  Extrude {-td, 0, 0} { Curve{arc[q]}; }
EndFor
Recursive Delete { Point{pc}; }

// ---------------------------------------------------------------- glue
BooleanFragments{ Surface{:}; Delete; }{}

// ---------------------------------------------------------------- mesh
// Every straight curve gets n = max(1, round(L/h)) elements (L = length).
// The door O-grid needs equal counts on opposite sides of each patch: the
// 45 deg arcs get the count of the half square side, and the radial lines
// on the axes (rd..a) that of the diagonals (rd..a*sqrt(2)).
nsq = Round(a/h);
If (nsq < 1)
  nsq = 1;
EndIf
nrad = Round((a*Sqrt(2) - rd)/h);
If (nrad < 1)
  nrad = 1;
EndIf
allc[] = Curve{:};
For ic In {0:#allc[]-1}
  cc = allc[ic];
  pp[] = PointsOf{ Curve{cc}; };
  p0[] = Point{pp[0]};
  p1[] = Point{pp[1]};
  ch = Sqrt((p1[0]-p0[0])^2 + (p1[1]-p0[1])^2 + (p1[2]-p0[2])^2);
  n = Round(ch/h);
  If (n < 1)
    n = 1;
  EndIf
  Transfinite Curve{cc} = n + 1;
EndFor
e = 1e-5;
// door arcs, front and inner end of the ring
c_arc[]  = Curve In BoundingBox{xf-e, yc-rd-e, -rd-e, xf+e, yc+rd+e, rd+e};
c_arc[] += Curve In BoundingBox{xf-td-e, yc-rd-e, -rd-e, xf-td+e, yc+rd+e, rd+e};
Transfinite Curve{c_arc[]} = nsq + 1;
// radial lines on the axes of the O-grid
c_rad[]  = Curve In BoundingBox{xf-e, yc-e, rd-e, xf+e, yc+e, a+e};
c_rad[] += Curve In BoundingBox{xf-e, yc-e, -a-e, xf+e, yc+e, -rd+e};
c_rad[] += Curve In BoundingBox{xf-e, yc+rd-e, -e, xf+e, yc+a+e, e};
c_rad[] += Curve In BoundingBox{xf-e, yc-a-e, -e, xf+e, yc-rd+e, e};
Transfinite Curve{c_rad[]} = nrad + 1;
Transfinite Surface{:};
Recombine Surface{:};

// ---------------------------------------------------------------- groups
s_front[] = Surface In BoundingBox{xf-e, -e, zl-e, xf+e, H+e, zr+e};
s_back[]  = Surface In BoundingBox{xb-e, -e, zl-e, xb+e, H+e, zr+e};
s_left[]  = Surface In BoundingBox{xb-e, -e, zl-e, xf+e, H+e, zl+e};
s_right[] = Surface In BoundingBox{xb-e, -e, zr-e, xf+e, H+e, zr+e};
s_topall[] = Surface In BoundingBox{xb-e, H-e, zl-e, xf+e, H+e, zr+e};
s_tf[]    = Surface In BoundingBox{xb-e, H-e, zl-e, xb+bf+e, H+e, zr+e};
s_tf[]   += Surface In BoundingBox{xf-bf-e, H-e, zl-e, xf+e, H+e, zr+e};
s_tf[]   += Surface In BoundingBox{xb-e, H-e, zl-e, xf+e, H+e, -a+e};
s_tf[]   += Surface In BoundingBox{xb-e, H-e, a-e, xf+e, H+e, zr+e};
s_tf[]    = Unique(s_tf[]);
s_top[]   = s_topall[];
s_top[]  -= s_tf[];
s_cross[] = Surface In BoundingBox{-c-e, -e, -a-e, c+e, hc+e, a+e};
s_base[]  = Surface In BoundingBox{xb-e, -e, zl-e, xf+e, e, zr+e};
s_base[] -= s_cross[];
s_ring[]  = Surface In BoundingBox{xf-td-e, yc-rd-e, -rd-e, xf+e, yc+rd+e, rd+e};
s_rf[]    = Surface In BoundingBox{xb-e, y1-e, zl-e, xb+gd+e, ys+e, zl+gd+e};
s_rf[]   += Surface In BoundingBox{xb-e, y1-e, zr-gd-e, xb+gd+e, ys+e, zr+e};
s_rf[]   -= s_back[];
s_rf[]   -= s_left[];
s_rf[]   -= s_right[];
s_beads[] = Surface{:};
s_beads[] -= s_front[];
s_beads[] -= s_back[];
s_beads[] -= s_left[];
s_beads[] -= s_right[];
s_beads[] -= s_topall[];
s_beads[] -= s_cross[];
s_beads[] -= s_base[];
s_beads[] -= s_ring[];
s_beads[] -= s_rf[];

Physical Surface("front", 1)       = {s_front[]};
Physical Surface("back", 2)        = {s_back[]};
Physical Surface("left", 3)        = {s_left[]};
Physical Surface("right", 4)       = {s_right[]};
Physical Surface("top", 5)         = {s_top[]};
Physical Surface("base_frame", 6)  = {s_base[]};
Physical Surface("base_cross", 7)  = {s_cross[]};
Physical Surface("door_ring", 8)   = {s_ring[]};
Physical Surface("rear_flange", 9) = {s_rf[]};
Physical Surface("top_frame", 10)  = {s_tf[]};
Physical Surface("beads", 12)      = {s_beads[]};

c_bot[]  = Curve In BoundingBox{xb-e, -e, zl-e, xf+e, e, zl+e};
c_bot[] += Curve In BoundingBox{xb-e, -e, zr-e, xf+e, e, zr+e};
c_bot[] += Curve In BoundingBox{xb-e, -e, zl-e, xb+e, e, zr+e};
c_bot[] += Curve In BoundingBox{xf-e, -e, zl-e, xf+e, e, zr+e};
Physical Curve("bottom_edge", 11) = {c_bot[]};

p_feet[]  = Point In BoundingBox{xb-e, -e, zl-e, xb+e, e, zl+e};
p_feet[] += Point In BoundingBox{xb-e, -e, zr-e, xb+e, e, zr+e};
p_feet[] += Point In BoundingBox{xf-e, -e, zl-e, xf+e, e, zl+e};
p_feet[] += Point In BoundingBox{xf-e, -e, zr-e, xf+e, e, zr+e};
Physical Point("feet", 21) = {p_feet[]};
Physical Point("spring_top_left", 22)     = Point In BoundingBox{-e, ys-e, zl-e, e, ys+e, zl+e};
Physical Point("spring_top_right", 23)    = Point In BoundingBox{-e, ys-e, zr-e, e, ys+e, zr+e};
Physical Point("damper_bottom_left", 24)  = Point In BoundingBox{-e, -e, -zd-e, e, e, -zd+e};
Physical Point("damper_bottom_right", 25) = Point In BoundingBox{-e, -e, zd-e, e, e, zd+e};
