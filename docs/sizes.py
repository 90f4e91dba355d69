#!/usr/bin/env python3
"""Issue 39's size criterion: lines of code of every file of engine/src and samples/src and of every
function in them (blank lines, comments and `#[cfg(test)] mod tests` aside). Prints the files
over 700 and the functions over 120 (none: two empty lists), then the largest of each.

    python3 docs/sizes.py
"""
import os,re,sys
def code_lines(path):
    lines=open(path).read().split('\n')
    # drop #[cfg(test)] mod tests { ... } blocks at top level
    out=[];i=0;n=len(lines)
    while i<n:
        l=lines[i]
        if l.strip()=='#[cfg(test)]' and i+1<n and re.match(r'\s*mod tests',lines[i+1]):
            depth=0;started=False
            j=i+1
            while j<n:
                depth+=lines[j].count('{')-lines[j].count('}')
                if '{' in lines[j]: started=True
                if started and depth<=0: break
                j+=1
            i=j+1; continue
        out.append(l); i+=1
    cnt=0
    for l in out:
        t=l.strip()
        if not t or t.startswith('//'): continue
        cnt+=1
    return cnt,out
def funcs(out):
    res=[]
    for i,l in enumerate(out):
        m=re.match(r'\s*(pub(\([a-z]+\))? )?(unsafe )?fn (\w+)',l)
        if m:
            depth=0;started=False;j=i;cnt=0
            while j<len(out):
                t=out[j].strip()
                if t and not t.startswith('//'): cnt+=1
                depth+=out[j].count('{')-out[j].count('}')
                if '{' in out[j]: started=True
                if started and depth<=0: break
                if out[j].rstrip().endswith(';') and not started: break
                j+=1
            res.append((cnt,m.group(4)))
    return res
big=[];bigf=[];allf=[];allc=[]
for root in ['engine/src','samples/src']:
    for d,_,fs in os.walk(root):
        for f in fs:
            if f.endswith('.rs'):
                p=os.path.join(d,f); c,out=code_lines(p); allc.append((c,p))
                if c>700: big.append((c,p))
                for n,name in funcs(out):
                    allf.append((n,p,name))
                    if n>120: bigf.append((n,p,name))
print(sorted(big,reverse=True)); print(sorted(bigf,reverse=True))
print("largest file:", max(allc)); print("largest function:", max(allf))
